"""End-to-end run of scripts/lunar_lander.py on the small preset, judged by its summary."""

from __future__ import annotations

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_small_lander_run_wins_beyond_the_target_and_lands_in_it(tmp_path):
    out = tmp_path / "lander"
    proc = subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "lunar_lander.py"), "--preset", "small",
         "--out", str(out), "--episodes", "60", "--no-progress", "--require-success", "0.95"],
        capture_output=True, text=True, cwd=ROOT, timeout=1200,
        env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["system"] == "lunar_lander" and summary["preset"] == "small"
    assert summary["sound"] is False  # empirical over-approximation of the pymunk simulator
    assert summary["period"] == 9
    assert summary["winning_states"] > 1.3 * summary["target_states"] > 0
    assert summary["game_steps"] >= 3
    cl = summary["closed_loop"]
    assert cl["episodes"] == 60 and cl["success_rate"] >= 0.95
    assert set(cl["failure_reasons"]) <= {"hard_landing", "outside_pad", "hull_contact"}
    for name in ("controller.redax", "winning_set.png", "trajectories.png", "trace.png"):
        assert (out / name).stat().st_size > 1000
