"""The flags every synthesis program takes, and which of them determine a run's result."""

from __future__ import annotations

import argparse

from redax.abstraction.parallel import KINDS
from redax.core.types import JSONObject
from redax.errors import PersistError
from redax.files.checkpoint import checkpoint_config
from redax_cli.exits import EXIT_MEMORY
from redax_cli.flags import not_a_folder, out_folder, real, whole
from redax_cli.jsondata import block, plain

CHECKPOINT_SHARE = 0.05
"""At most this fraction of a run's time goes into periodic checkpoint saves."""
RUN_ONLY = frozenset({
    "out", "episodes", "executor", "scheduler", "workers", "checkpoint", "checkpoint_every",
    "checkpoint_seconds", "resume", "max_memory", "no_progress", "no_figures",
    "require_success", "engine_noise", "steps", "reset_episodes"})
"""Flags that do not change a run's result (a resume may change them)."""


def add_common_flags(parser: argparse.ArgumentParser, default_out: str) -> None:
    """Flags every program takes."""
    parser.add_argument("--out", default=default_out, type=out_folder,
                        help="output folder for summary.json, the controller and the figures; "
                             "one run at a time owns it (default: {default_out})"
                             .replace("{default_out}", default_out))
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the samplers, the over-approximator and the initial "
                             "states; the same seed prints the same numbers (default: 0)")
    parser.add_argument("--episodes", type=whole(1), default=200,
                        help="closed-loop episodes from random winning states (default: 200)")
    parser.add_argument("--reset-episodes", type=whole(0), default=200,
                        help="closed-loop episodes from the environment's own reset(seed=i) "
                             "distribution, i = seed, seed + 1, ...; 0 skips them "
                             "(default: 200)")
    parser.add_argument("--steps", type=whole(0), default=None,
                        help="cap on game iterations (default: run to the fixed point)")
    parser.add_argument("--executor", default="auto", choices=list(KINDS),
                        help="where sampling runs: in-process for small jobs and a process pool "
                             "for large ones (auto), forced, or on a Dask / Ray cluster "
                             "(pip install 'redax[dask]' / 'redax[ray]') (default: auto)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler (tcp://host:8786) or Ray address; without it "
                             "dask / ray start local workers (default: none)")
    parser.add_argument("--workers", type=whole(1), default=None,
                        help="local workers of process / thread / dask / ray (default: cores)")
    parser.add_argument("--chunk-size", type=whole(1), default=None,
                        help="simulated boxes per sampling task (each task's random numbers "
                             "are seeded by its index, so a result depends on this, never on "
                             "the executor) (default: 512 when simulating, 16384 for interval "
                             "enclosures)")
    parser.add_argument("--checkpoint", default=None, metavar="FILE", type=not_a_folder,
                        help="save the game (winning set, controller so far, trace) to FILE and "
                             "the finished sampling tasks to FILE.samples.npz while the run "
                             f"goes, spending at most {CHECKPOINT_SHARE:.0%}% of its time on "
                             "saving, and when it is interrupted (a finished run's result is "
                             "in --out) (default: none)")
    parser.add_argument("--checkpoint-every", type=whole(1), default=1, metavar="K",
                        help="save the game checkpoint every K iterations (default: 1)")
    parser.add_argument("--checkpoint-seconds", type=real(0.0), default=None, metavar="T",
                        help="also save it every T seconds (default: none)")
    parser.add_argument("--resume", default=None, metavar="FILE",
                        help="continue the game saved in FILE (and reuse FILE.samples.npz), "
                             "saving to it unless --checkpoint is given; the run's flags must "
                             "be those FILE was saved with, and the result equals an "
                             "uninterrupted run (default: none)")
    parser.add_argument("--max-memory", type=whole(1), default=None, metavar="BYTES",
                        help="cap CUDD's memory; past it the program stops cleanly with exit code "
                             f"{EXIT_MEMORY}, saving the last sound result (default: no cap)")
    parser.add_argument("--coarsen-memory", type=real(0.0, 1.0, open_low=True), default=None,
                        metavar="FRACTION",
                        help="with --pre coarsening and --max-memory: also coarsen whenever CUDD "
                             "uses more than FRACTION of the cap (default: node budget only)")
    parser.add_argument("--no-progress", action="store_true",
                        help="hide the tqdm progress bars")
    parser.add_argument("--no-figures", action="store_true",
                        help="skip the PNG figures (faster)")


def run_config(args: argparse.Namespace) -> JSONObject:
    """The flags that determine a run's result (recorded in its checkpoints), as JSON data."""
    return block(plain({k: v for k, v in sorted(vars(args).items()) if k not in RUN_ONLY}))


def check_resume(args: argparse.Namespace, config: JSONObject) -> None:
    """Refuse `--resume FILE` when FILE was saved by a run with other flags, naming them."""
    saved = checkpoint_config(args.resume)
    diff = [k for k in config if k in saved and saved[k] != config[k]]
    if diff:
        was = ", ".join(f"{_flag(k, saved[k])}" for k in diff)
        now = ", ".join(f"{_flag(k, config[k])}" for k in diff)
        raise PersistError(f"--resume {args.resume!r} was saved by a run with {was}, not {now}: "
                           "resume with the flags it was saved with, or start afresh without "
                           "--resume")


def _flag(key: str, value: object) -> str:
    name = "--" + key.replace("_", "-")
    if isinstance(value, bool):
        return name if value else f"no {name}"
    return f"{name} {value}"

