"""Dubins patrol: visit regions A and B around an obstacle, forever (Büchi).

A thin caller of `redax_cli/patrol.py` (also the command `redax patrol`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.patrol import main, parse  # noqa: F401  (parse: the README's commands are checked)

if __name__ == "__main__":
    sys.exit(run_main(main))
