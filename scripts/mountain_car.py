"""Drive Gymnasium's MountainCar-v0 to the flag with a formally synthesized controller.

A thin caller of `redax_cli/mountain_car.py` (also the command `redax mountain-car`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.mountain_car import main

if __name__ == "__main__":
    sys.exit(run_main(main))
