"""scripts/lander_game_growth.py on coarse grids: the 6-D landing game it measures, exact or
coarsened, grows monotonely (the exact one to a fixed point), its reports stay consistent, and
a bad grid is refused by name."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.scripts.test_dubins_script import ROOT

SCRIPT = os.path.join(ROOT, "scripts", "lander_game_growth.py")
ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": ROOT}


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, SCRIPT, *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, env=ENV)


def test_the_game_grows_monotonely_to_a_fixed_point(tmp_path):
    out = tmp_path / "growth.json"
    proc = run("--bits", "5,5,4,4,3,3", "--steps", "30", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    m = json.loads(out.read_text())
    steps = m["steps"]
    assert m["fixed_point"] and len(steps) < 30
    states = [s["states"] for s in steps]
    assert states == sorted(states) and states[-1] == states[-2]
    assert all(0.0 <= s["start_box_won"] <= 1.0 for s in steps)
    tops = [s["top_py"] for s in steps]
    assert all(t is not None for t in tops) and tops == sorted(tops)
    assert m["bits"] == {"px": 5, "py": 5, "vx": 4, "vy": 4, "theta": 3, "omega": 3}


def test_the_coarsening_game_is_monotone_too(tmp_path):
    out = tmp_path / "growth.json"
    proc = run("--bits", "6,6,5,5,3,4", "--max-nodes", "2000", "--steps", "30", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    steps = json.loads(out.read_text())["steps"]
    assert any(s["coarsened"] for s in steps)
    states = [s["states"] for s in steps]
    assert states == sorted(states)


def test_a_grid_of_the_wrong_length_is_refused():
    proc = run("--bits", "5,5,4")
    assert proc.returncode == 2
    assert "--bits takes 6 positive integers" in proc.stderr
