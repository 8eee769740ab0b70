"""scripts/bench_orders.py and scripts/bench_defaults.py on the README's double integrator: every
order of its groups wins the same cells, the default order is among them, both engines give the
same game, and a bad problem name is refused. Seconds are reported, never asserted."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys

from tests.scripts.test_dubins_script import ROOT

ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": ROOT}


def run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", script), *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=600, env=ENV)


def test_every_order_of_the_groups_is_tried_and_wins_the_same_cells(tmp_path) -> None:
    out = tmp_path / "orders.json"
    proc = run("bench_orders.py", "--problems", "double_integrator", "--cutoff", "1000",
               "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    (result,) = json.loads(out.read_text())
    assert sorted(result["default_order"]) == ["p", "u", "v"]
    tried = sorted(tuple(r["order"]) for r in result["runs"])
    assert tried == sorted(itertools.permutations(["p", "u", "v"]))
    assert all(r["cpu"] is not None and r["steps"] == result["runs"][0]["steps"]
               for r in result["runs"])
    assert result["winning"] == 9221  # the README's figure, whatever the order
    assert result["best_cpu"] <= result["default_cpu"]


def test_the_defaults_table_has_both_engines_and_the_processes(tmp_path) -> None:
    out = tmp_path / "defaults.json"
    proc = run("bench_defaults.py", "--problems", "double_integrator", "--repeat", "1",
               "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    table = json.loads(out.read_text())
    rows = table["problems"]
    assert {(r["order"], r["engine"]) for r in rows} == {
        (o, e) for o in ("default", "best") for e in ("oxidd", "cudd")}
    assert len({(r["winning"], r["steps"]) for r in rows}) == 1
    assert [p["what"] for p in table["processes"]] == [
        "import redax", "dubins process (oxidd)", "dubins process (cudd)"]
    assert all("591,302 winning states" in p["output"] for p in table["processes"][1:])


def test_an_unknown_problem_is_refused_by_name() -> None:
    proc = run("bench_orders.py", "--problems", "cartpole")
    assert proc.returncode == 2 and "unknown problems ['cartpole']" in proc.stderr
