"""Replay a saved controller in the environment it names.

A thin caller of `redax_cli/rollout.py` (also the command `redax rollout`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.rollout import main, parse  # noqa: F401  (parse: the README's commands are checked)

if __name__ == "__main__":
    sys.exit(run_main(main))
