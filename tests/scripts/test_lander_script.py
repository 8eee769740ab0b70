"""End-to-end run of scripts/lunar_lander.py on the tiny preset, judged by its summary."""

from __future__ import annotations

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_tiny_lander_run_lands_from_resets_and_from_the_winning_set(tmp_path):
    out = tmp_path / "lander"
    proc = subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "lunar_lander.py"), "--design",
         "monolithic", "--preset", "tiny", "--out", str(out), "--episodes", "60",
         "--reset-episodes", "60", "--no-progress", "--require-success", "0.95"],
        capture_output=True, text=True, cwd=ROOT, timeout=1200,
        env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["system"] == "lunar_lander" and summary["preset"] == "tiny"
    assert summary["sound"] is True  # interval enclosure of the identified model
    assert "identified free-flight model" in summary["abstraction"]["soundness"]
    assert summary["period"] == 9 and summary["fixed_point"]
    assert summary["winning_states"] > 1.2 * summary["target_states"] > 0
    assert summary["closed_loop"]["episodes"] == 60
    assert summary["closed_loop"]["success_rate"] >= 0.95
    fr = summary["from_reset"]
    assert set(fr) >= {"episodes", "winning_starts", "successes", "success_rate", "reasons"}
    assert fr["episodes"] == 60 and fr["winning_starts"] >= 45
    assert fr["success_rate"] >= 0.95 and fr["reasons"].get("landed") == fr["successes"]
    for name in ("controller.redax", "winning_set.png", "trajectories.png", "landings.png",
                 "trace.png"):
        assert (out / name).stat().st_size > 1000
