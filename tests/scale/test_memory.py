"""Memory budgets: past --max-memory the Dubins program stops cleanly (message, exit code 4)
with a loadable checkpoint of the last sound iterate, and resuming it without the cap gives the
uninterrupted result."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from redax.core.bdd import default_engine
from redax.models.dubins import dubins_problem
from redax.synthesis.game_checkpoint import load_game_checkpoint

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# bytes: CUDD holds ~17.7 MB after the 6-bit abstraction, ~20 MB at step 5; oxidd (live nodes
# and its 5.2 MB apply cache) 5.29 MB after it, 5.63 MB at step 3 and 6.04 MB at step 5
CAP = {"oxidd": 5_600_000}.get(default_engine(), 18_000_000)


def dubins(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "dubins.py"), "--bits",
                           "6", "--episodes", "10", "--no-progress", "--no-figures", *args],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)


@pytest.fixture(scope="module")
def capped(tmp_path_factory):
    out = tmp_path_factory.mktemp("capped")
    return out, dubins("--out", str(out), "--max-memory", str(CAP),
                       "--checkpoint", str(out / "game.redax"))


def test_exceeding_the_cap_fails_cleanly_with_a_loadable_checkpoint(capped) -> None:
    out, proc = capped
    assert proc.returncode == 4, proc.stderr
    assert f"FAILED: the BDD memory cap --max-memory {CAP} bytes was exceeded" in proc.stderr
    assert "complete iterations" in proc.stderr and "--resume" in proc.stderr
    assert "Traceback" not in proc.stderr
    problem = dubins_problem(6)
    saved = load_game_checkpoint(out / "game.redax", problem.mgr)
    assert saved.kind == "reach" and not saved.fixed_point and len(saved.trace) >= 1
    assert f"after {len(saved.trace)} complete iterations" in proc.stderr
    assert saved.trace[-1]["states"] > saved.trace[0]["states"] > 0
    target = problem.target()
    assert (target.pred & ~saved.z) == problem.mgr.false  # the basin holds the target
    if saved.controller is not None:
        assert saved.controller.winning == saved.z and saved.controller.sound
    assert (out / "game.redax.samples.npz").stat().st_size > 1000


def test_resuming_without_the_cap_gives_the_uninterrupted_result(capped, tmp_path) -> None:
    out, _ = capped
    full = dubins("--out", str(tmp_path / "full"))
    resumed = dubins("--out", str(tmp_path / "resumed"), "--resume", str(out / "game.redax"))
    assert full.returncode == 0 and resumed.returncode == 0, resumed.stderr
    a = json.loads((tmp_path / "full" / "summary.json").read_text())
    b = json.loads((tmp_path / "resumed" / "summary.json").read_text())
    for key in ("winning_states", "game_steps", "fixed_point", "bdd_nodes"):
        assert a[key] == b[key]
    assert [r["states"] for r in a["trace"]] == [r["states"] for r in b["trace"]]
    # a finished run's result is its --out; its checkpoint holds an iterate of the same run
    done = load_game_checkpoint(out / "game.redax")
    assert [r["states"] for r in done.trace] == [r["states"] for r in a["trace"]][:len(done.trace)]


def test_the_coarsening_budget_can_trigger_on_memory() -> None:
    from redax.pipeline.stages import NodeBudget

    problem = dubins_problem(5)
    z = problem.target()
    mgr = problem.mgr
    used = mgr.memory_in_use()
    assert used > 0
    assert not NodeBudget(10**9, mgr, memory_fraction=0.5).exceeded(z)  # no cap: nodes only
    mgr.set_max_memory(4 * used)
    assert NodeBudget(10**9, mgr, memory_fraction=0.1).exceeded(z)
    assert not NodeBudget(10**9, mgr, memory_fraction=0.9).exceeded(z)
    assert NodeBudget(1, mgr).exceeded(z) and not NodeBudget(10**9, mgr).exceeded(z)
