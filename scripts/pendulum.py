"""Swing Gymnasium's Pendulum-v1 up and hold it upright with a formally synthesized controller.

A thin caller of `redax_cli/pendulum.py` (also the command `redax pendulum`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.pendulum import main

if __name__ == "__main__":
    sys.exit(run_main(main))
