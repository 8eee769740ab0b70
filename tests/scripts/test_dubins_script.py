"""End-to-end runs of scripts/dubins.py and scripts/rollout.py, judged by their outputs."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TIMINGS = {"abstraction_seconds", "synthesis_seconds", "rollout_seconds", "trace"}


def run(script: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", script), *args],
                          capture_output=True, text=True, cwd=ROOT, env=env, check=check,
                          timeout=600)


@pytest.fixture(scope="module")
def sound_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("dubins")
    proc = run("dubins.py", "--bits", "6", "--out", str(out), "--episodes", "60",
               "--no-progress", "--require-success", "1.0")
    return out, proc


def test_sound_dubins_run_wins_and_every_run_reaches_the_target(sound_run):
    out, proc = sound_run
    summary = json.loads((out / "summary.json").read_text())
    for key in ("system", "states_total", "target_states", "winning_states", "game_steps",
                "fixed_point", "abstraction_seconds", "synthesis_seconds", "bdd_nodes",
                "closed_loop", "sound"):
        assert key in summary
    assert summary["system"] == "dubins" and summary["sound"] is True
    assert summary["states_total"] == 64**3
    assert summary["winning_states"] > 4 * summary["target_states"] > 0
    assert summary["fixed_point"] and summary["game_steps"] >= 3
    cl = summary["closed_loop"]
    assert cl["episodes"] == 60 and cl["successes"] == 60 and cl["success_rate"] == 1.0
    assert cl["all_met_spec"] and cl["max_steps"] <= summary["game_steps"]
    assert "60/60 reached the target" in proc.stdout
    for name in ("controller.redax", "winning_set.png", "trajectories.png", "trace.png"):
        assert (out / name).stat().st_size > 1000


def test_rollout_replays_the_saved_controller_into_a_gif(sound_run, tmp_path):
    out, _ = sound_run
    gif = tmp_path / "episodes.gif"
    proc = run("rollout.py", str(out / "controller.redax"), "--episodes", "10", "--gif",
               str(gif), "--gif-episodes", "2")
    assert "10/10 succeeded" in proc.stdout
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")


def test_rollout_rejects_a_corrupt_controller(tmp_path):
    bad = tmp_path / "bad.redax"
    bad.write_text('{"format": "redax", "format_version": 1')
    proc = run("rollout.py", str(bad), check=False)
    assert proc.returncode != 0
    assert "truncated or corrupt" in proc.stderr


def test_two_runs_with_the_default_seed_print_the_same_numbers(tmp_path):
    args = ["--bits", "5", "--sampler", "random", "--samples", "3000", "--width", "0.1",
            "--episodes", "20",
            "--no-progress", "--no-figures"]
    a, b = tmp_path / "a", tmp_path / "b"
    run("dubins.py", *args, "--out", str(a))
    run("dubins.py", *args, "--out", str(b))
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    for s in (sa, sb):
        for k in TIMINGS:
            s.pop(k)
        s["variable_order"]["chosen_by_game"].pop("probe_cpu_seconds")  # the probe's time
    assert sa == sb  # the probe's choice and node counts included
    # a box 3.2 cells wide always holds a whole cell, so no box is dropped
    assert sa["abstraction"]["samples"]["F_x"] == 3000


def test_reach_avoid_with_an_obstacle(tmp_path):
    out = tmp_path / "avoid"
    run("dubins.py", "--bits", "6", "--obstacle", "0.6", "1.2", "-0.6", "0.6", "--out",
        str(out), "--episodes", "40", "--no-progress", "--no-figures",
        "--require-success", "1.0")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["obstacles"] == [[0.6, 1.2, -0.6, 0.6]]
    assert summary["closed_loop"]["success_rate"] == 1.0


def test_help_explains_every_flag():
    proc = run("dubins.py", "--help")
    for flag in ("--bits", "--sampler", "--samples", "--overapprox", "--pre", "--obstacle",
                 "--episodes", "--out", "--seed", "--executor"):
        assert flag in proc.stdout
