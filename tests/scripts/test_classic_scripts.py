"""scripts/pendulum.py and scripts/mountain_car.py end to end at CI size: synthesize, save and
fly on the unmodified Gymnasium environments from reset(seed=i)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from redax import load_controller

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _run(script: str, out: str, *flags: str) -> dict:
    subprocess.run([sys.executable, os.path.join(ROOT, "scripts", script), "--out", out,
                    "--no-progress", "--executor", "serial", *flags], check=True, cwd=ROOT,
                   capture_output=True, text=True, timeout=300,
                   env={**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": ROOT})
    with open(os.path.join(out, "summary.json")) as fh:
        return json.load(fh)


@pytest.mark.parametrize("script, env_id, flags", [
    ("pendulum.py", "Pendulum-v1", ["--bits", "7"]),
    ("mountain_car.py", "MountainCar-v0", ["--bits", "9", "--no-figures"]),
])
def test_script_succeeds_from_the_environments_resets(tmp_path, script, env_id, flags):
    out = str(tmp_path / "out")
    s = _run(script, out, "--reset-episodes", "60", "--episodes", "20", *flags)
    fr, cl = s["from_reset"], s["closed_loop"]
    assert cl["episodes"] == 20 and cl["successes"] == 20 and cl["all_met_spec"]
    assert s["env_id"] == env_id and s["sound"] is True
    assert {"episodes", "winning_starts", "successes", "success_rate"} <= set(fr)
    assert fr["episodes"] == 60 and fr["winning_starts"] == 60
    assert fr["successes"] == 60 and fr["success_rate"] == 1.0
    ctrl = load_controller(os.path.join(out, "controller.redax"))
    assert ctrl.meta["env_id"] == env_id and ctrl.winning_set.count() == s["winning_states"]
    if "--no-figures" not in flags:
        assert os.path.exists(os.path.join(out, "winning_set.png"))
