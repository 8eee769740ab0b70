"""`redax lander`'s cascade run, end to end on a step-capped outer game (the plumbing: the
summary's keys, the guarantee and its assumptions, the one-file cascade loading as a policy),
and its refusal of the one-game design's flags."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from copy import deepcopy

import numpy as np

from controllers.cascade_policy import CascadePolicy
from controllers.load import SavedCascadePolicy, load_policy

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "lunar_lander.py")


def _run(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, SCRIPT, *argv], capture_output=True, text=True,
                          cwd=ROOT, timeout=900, env={**os.environ, "MPLBACKEND": "Agg"})


def test_a_step_capped_cascade_run_writes_its_summary_and_one_loadable_file(tmp_path) -> None:
    out = tmp_path / "lander"
    proc = _run("--out", str(out), "--steps", "4", "--reset-episodes", "3", "--episodes", "2",
                "--no-progress", "--no-figures")
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["design"] == "cascade" and s["sound"] is True
    assert s["game_steps"] == 4 and s["fixed_point"] is False
    assert "identified free-flight model" in s["guarantee"] and len(s["assumptions"]) >= 4
    assert s["inner"]["switch_frames"]["-a->+a"] == 19
    assert s["inner"]["switch_frames"]["init->0"] == 19
    assert s["from_reset"]["episodes"] == 3
    assert s["winning_states"] > s["target_states"] > 0
    policy = load_policy(out / "controller.redax")
    assert isinstance(policy, CascadePolicy) and policy.period == 19
    # a loaded cascade pickles as its file's bytes and its memory, and its copy acts the same
    policy.reset()
    obs = np.array([0.05, 1.2, 0.1, -0.2, 0.02, 0.01])
    policy(obs)
    blob = pickle.dumps(policy)
    assert len(blob) < (out / "controller.redax").stat().st_size + 4096
    copy = pickle.loads(blob)
    assert isinstance(copy, SavedCascadePolicy)
    assert np.array_equal(copy._state, policy._state, equal_nan=True)
    nxt = obs + 0.001
    assert np.array_equal(copy(nxt), policy(nxt)) and copy.last_info == policy.last_info
    deep = deepcopy(policy)
    assert deep.tables is not policy.tables and np.array_equal(deep(nxt), policy(nxt))
    assert "from env.reset()" in proc.stdout


def test_flags_of_the_one_game_design_are_refused_by_name(tmp_path) -> None:
    proc = _run("--out", str(tmp_path / "x"), "--preset", "tiny", "--checkpoint",
                str(tmp_path / "c.redax"))
    assert proc.returncode == 2
    assert "--preset, --checkpoint apply to --design monolithic only" in proc.stderr
