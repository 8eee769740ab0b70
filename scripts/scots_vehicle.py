"""SCOTS v0.2's vehicle benchmark in redax, side by side with SCOTS's published figures.

A thin caller of `redax_cli/scots_vehicle.py` (also the command `redax scots-vehicle`).
"""

import sys

from redax_cli.exits import run_main
from redax_cli.scots_vehicle import main, parse  # noqa: F401  (parse: as the other scripts)

if __name__ == "__main__":
    sys.exit(run_main(main))
