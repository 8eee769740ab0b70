"""Wall and CPU seconds of reading, writing and pickling saved redax files.

Usage: ``python scripts/bench_file_io.py FILE... [--no-pickle]``, e.g. the ``controller.redax``
that ``redax lander --out /tmp/lander`` writes. For each file: `read_bundle` into a fresh manager,
`write_bundle` of what was read (binary format, to a temporary file), and, unless
``--no-pickle``, `pickle.dumps` and `pickle.loads` of `controllers.load_policy(FILE)` (what SB3
and process pools do with a policy). To compare two checkouts side by side, run it once in each,
one after the other (``PYTHONPATH=OTHER python OTHER/scripts/bench_file_io.py FILE``).
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from redax.files.persist import read_bundle, write_bundle

T = TypeVar("T")


def timed(row: dict[str, float], label: str, work: Callable[[], T]) -> T:
    """`work()`, recording its wall and CPU seconds in `row` under `label`."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = work()
    row[f"{label}_s"] = round(time.perf_counter() - wall, 2)
    row[f"{label}_cpu_s"] = round(time.process_time() - cpu, 2)
    return out


def bench(path: Path, with_pickle: bool) -> dict[str, float]:
    """The timings of one file, and its node count."""
    row: dict[str, float] = {}
    mgr, bundle = timed(row, "read", lambda: read_bundle(path))
    row["nodes"] = len(mgr.node_table(bundle.roots).var)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "copy.redax"
        timed(row, "write", lambda: write_bundle(out, mgr, bundle))
    if with_pickle:
        from controllers.load import load_policy

        policy = timed(row, "load_policy", lambda: load_policy(path))
        data = timed(row, "pickle_dumps", lambda: pickle.dumps(policy))
        timed(row, "pickle_loads", lambda: pickle.loads(data))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", type=Path, nargs="+", help="saved redax files")
    ap.add_argument("--no-pickle", action="store_true", help="skip the policy pickling")
    args = ap.parse_args()
    engine = os.environ.get("REDAX_BDD_ENGINE", "default")
    for path in args.files:
        row = bench(path, not args.no_pickle)
        print(json.dumps({"file": str(path), "engine": engine, **row}), flush=True)


if __name__ == "__main__":
    main()
