"""Dubins sequence: visit regions A, B and C in order, avoiding the obstacle.

A thin caller of `redax_cli/sequence.py` (also the command `redax sequence`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.sequence import main, parse  # noqa: F401  (parse: the README's commands are checked)

if __name__ == "__main__":
    sys.exit(run_main(main))
