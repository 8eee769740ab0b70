"""Balance Gymnasium's CartPole-v1 from its own resets with a formally synthesized controller.

A thin caller of `redax_cli/cartpole.py` (also the command `redax cartpole`).
"""

import sys

from redax_cli.cartpole import main
from redax_cli.exits import run_main

if __name__ == "__main__":
    sys.exit(run_main(main))
