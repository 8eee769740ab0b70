"""Synthesize a landing controller for the pymunk lunar lander, then fly it.

A thin caller of `redax_cli/lander.py` (also the command `redax lander`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.lander import main, parse  # noqa: F401  (parse: the README's commands are checked)

if __name__ == "__main__":
    sys.exit(run_main(main))
