"""Synthesize a controller for the paper's Dubins vehicle, then roll it out in redax/Dubins-v0.

A thin caller of `redax_cli/dubins.py` (also the command `redax dubins`).
"""

import sys

from redax_cli.dubins import main, parse  # noqa: F401  (parse: the README's commands are checked)
from redax_cli.exits import run_main

if __name__ == "__main__":
    sys.exit(run_main(main))
