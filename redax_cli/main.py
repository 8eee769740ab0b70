"""The `redax` command: one subcommand per program, each with the flags of its `--help`.

    redax dubins [flags]      synthesize-then-rollout the Dubins vehicle
    redax lander [flags]      the same for the pymunk lunar lander
    redax rollout FILE        replay a saved controller (winning starts, resets, a GIF)
    redax export FILE         a saved controller as a numpy lookup table (.npz) or C source
    redax patrol [flags]      Dubins patrol of two regions around an obstacle (Büchi)
    redax sequence [flags]    Dubins visit of three regions in order (reach on a product)
    redax pendulum [flags]    Gymnasium's Pendulum-v1: swing up and stay upright
    redax mountain-car [flags]  Gymnasium's MountainCar-v0: reach the flag
    redax cartpole [flags]    Gymnasium's CartPole-v1: balance to the time limit
    redax scots-vehicle [flags]  SCOTS v0.2's vehicle benchmark, beside SCOTS's figures

`python -m redax_cli ...` is the same command.
"""

from __future__ import annotations

import importlib
import sys

from redax_cli.exits import run_main

COMMANDS = {"dubins": "redax_cli.dubins", "lander": "redax_cli.lander",
            "rollout": "redax_cli.rollout", "export": "redax_cli.export",
            "patrol": "redax_cli.patrol", "sequence": "redax_cli.sequence",
            "pendulum": "redax_cli.pendulum",
            "mountain-car": "redax_cli.mountain_car",
            "cartpole": "redax_cli.cartpole",
            "scots-vehicle": "redax_cli.scots_vehicle"}
"""Each subcommand and the module whose `main(argv)` runs it."""


def main(argv: list[str] | None = None) -> int:
    """Run `redax COMMAND [flags]`; the exit code (2 for an unknown command)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"redax: unknown command {name!r} (known: {', '.join(COMMANDS)}); "
              "see redax --help", file=sys.stderr)
        return 2
    program = importlib.import_module(COMMANDS[name])
    sys.argv[0] = f"redax {name}"
    return run_main(lambda: program.main(rest))
