"""scripts/bench_bundle.py on a saved 5-bit Dubins controller: it writes the controller in both
formats, loads each back, finds the same functions in both (compared in one manager, where the
engine's node tables may list the nodes in another order) and reports sizes. Seconds are
reported, never asserted."""

from __future__ import annotations

import json
import shutil

from tests.persist.test_persist import DATA
from tests.scripts.test_bench_defaults import run


def test_both_formats_load_the_same_controller(tmp_path) -> None:
    path = tmp_path / "dubins5.redax"
    shutil.copy(f"{DATA}/dubins5_format1.redax", path)
    out = tmp_path / "rows.json"
    proc = run("bench_bundle.py", str(path), "--repeat", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(out.read_text())
    assert row["nodes_all_roots"] >= row["nodes_allowed"] > 1
    assert row["v2"]["bytes"] < row["v1"]["bytes"]
    assert (tmp_path / "dubins5.v1.redax").exists() and (tmp_path / "dubins5.v2.redax").exists()
