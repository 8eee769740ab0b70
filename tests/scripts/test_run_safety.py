"""Runs and files: bad flags, bad files, two runs into one folder, resumes with other flags,
Ctrl-C, and what a run leaves in (and beside) its output folder."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from redax.synthesis.controller_files import load_controller, save_controller
from tests.scripts.test_dubins_script import ROOT, run

RESULT_NAMES = {"summary.json", "controller.redax", "checkpoint.redax",
                "checkpoint.redax.samples.npz", "winning_set.png", "trajectories.png",
                "trace.png"}


def _interruptible() -> None:
    """In the child: SIGINT's default action back. A suite started in the background of a
    shell inherits SIGINT ignored, and Python then installs no KeyboardInterrupt for it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(script: str, *args: str) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, os.path.join(ROOT, "scripts", script), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env=env, preexec_fn=_interruptible)


def wait_for(predicate, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while not predicate():
        assert time.monotonic() - t0 < timeout, "timed out"
        time.sleep(0.01)


@pytest.fixture(scope="module")
def controller_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    run("dubins.py", "--bits", "5", "--out", str(out), "--episodes", "5", "--no-progress",
        "--no-figures")
    return out / "controller.redax"


# ------------------------------------------------------------------------------ flags
BAD_FLAGS = [
    ("dubins.py", ["--bits", "0"], "--bits"),
    ("dubins.py", ["--bits", "40"], "--bits"),
    ("dubins.py", ["--episodes", "-3"], "--episodes"),
    ("dubins.py", ["--max-memory", "0"], "--max-memory"),
    ("dubins.py", ["--margin", "nan"], "--margin"),
    ("dubins.py", ["--width", "inf"], "--width"),
    ("dubins.py", ["--width", "0"], "--width"),
    ("dubins.py", ["--obstacle", "0", "nan", "0", "1"], "--obstacle"),
    ("dubins.py", ["--obstacle", "1", "0", "0", "1"], "--obstacle"),
    ("dubins.py", ["--checkpoint-seconds", "nan"], "--checkpoint-seconds"),
    ("dubins.py", ["--coarsen-memory", "inf"], "--coarsen-memory"),
    ("dubins.py", ["--require-success", "nan"], "--require-success"),
    ("dubins.py", ["--chunk-size", "0"], "--chunk-size"),
    ("lunar_lander.py", ["--relative-margin", "nan"], "--relative-margin"),
    ("lunar_lander.py", ["--engine-noise=-inf"], "--engine-noise"),
    ("lunar_lander.py", ["--engine-noise", "nan"], "--engine-noise"),
    ("lunar_lander.py", ["--period", "0"], "--period"),
    ("rollout.py", ["C", "--fps", "0"], "--fps"),
    ("rollout.py", ["C", "--gif-episodes", "0"], "--gif-episodes"),
    ("rollout.py", ["C", "--episodes", "-1"], "--episodes"),
    ("rollout.py", ["C", "--gif", "/no/such/folder/x.gif"], "--gif"),
]


@pytest.mark.parametrize(("script", "args", "flag"), BAD_FLAGS,
                         ids=[f"{s}:{' '.join(a)}" for s, a, _ in BAD_FLAGS])
def test_bad_flags_are_argparse_errors(script, args, flag):
    proc = run(script, *args, check=False)
    assert proc.returncode == 2, proc.stderr
    assert f"error: argument {flag}" in proc.stderr and "Traceback" not in proc.stderr


def test_out_naming_a_file_is_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    proc = run("dubins.py", "--out", str(f), check=False)
    assert proc.returncode == 2 and "exists and is not a folder" in proc.stderr


def test_a_grid_too_large_to_sample_says_what_and_what_to_do(tmp_path):
    proc = run("dubins.py", "--bits", "20", "--out", str(tmp_path / "o"), "--no-progress",
               check=False)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "needs 2.2e+12 samples" in proc.stderr and "RandomBoxes" in proc.stderr
    assert "--max-memory" not in proc.stderr


# ------------------------------------------------------------------------------ files
@pytest.mark.parametrize("content", [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff",
                                     b"\x1f\x8b\x08\x00\xff\xfe", os.urandom(64) + b"\xff"],
                         ids=["png", "gzip", "random"])
def test_binary_files_as_controller_or_resume_name_the_file(tmp_path, content):
    bad = tmp_path / "not_a_controller.bin"
    bad.write_bytes(content)
    for proc in (run("rollout.py", str(bad), check=False),
                 run("dubins.py", "--bits", "5", "--resume", str(bad), "--out",
                     str(tmp_path / "o"), "--no-progress", check=False)):
        assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
        assert "not_a_controller.bin" in proc.stderr and "binary data" in proc.stderr


@pytest.mark.parametrize(("change", "says"), [
    ({"env_id": "nowhere/Nothing-v0"}, "'nowhere/Nothing-v0' is not registered"),
    ({"actions": None}, "does not say its actions"),
    ({"actions": [{"input": {"v": 0.25, "omega": 0.0}, "action": [0.25, 0.0], "cost": None}]},
     "its action table has no row for the inputs"),
])
def test_a_controller_that_is_not_what_it_claims_is_refused(tmp_path, controller_file, change,
                                                            says):
    ctrl = load_controller(controller_file)
    path = tmp_path / "claims.redax"
    save_controller(path, ctrl, **{**ctrl.meta, **change})
    proc = run("rollout.py", str(path), "--episodes", "2", check=False)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "claims.redax" in proc.stderr and says in proc.stderr


# ------------------------------------------------------------------------------ runs
def test_a_second_run_into_the_same_folder_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "X"
    lock = tmp_path / ".X.lock"
    first = start("dubins.py", "--bits", "7", "--out", str(out), "--no-progress",
                  "--no-figures", "--episodes", "20")
    wait_for(lambda: lock.exists() and str(first.pid) in lock.read_text())
    second = run("dubins.py", "--bits", "6", "--seed", "1", "--out", str(out),
                 "--no-progress", "--no-figures", check=False)
    assert first.wait(timeout=600) == 0, first.stderr.read()
    assert second.returncode == 1 and f"process {first.pid}" in second.stderr
    assert "in use by another run" in second.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["abstraction"]["bits"] == 7
    assert load_controller(out / "controller.redax").prec["px"] == 7


def test_resume_refuses_a_checkpoint_saved_with_other_flags(tmp_path):
    ck = tmp_path / "c.redax"
    run("dubins.py", "--bits", "6", "--checkpoint", str(ck), "--out", str(tmp_path / "a"),
        "--no-progress", "--no-figures", "--episodes", "5")
    proc = run("dubins.py", "--bits", "5", "--resume", str(ck), "--out", str(tmp_path / "b"),
               "--no-progress", "--no-figures", check=False)
    assert proc.returncode == 1 and "--bits 6, not --bits 5" in proc.stderr
    assert not (tmp_path / "b" / "summary.json").exists()
    ok = run("dubins.py", "--bits", "6", "--resume", str(ck), "--out", str(tmp_path / "c"),
             "--no-progress", "--no-figures", "--episodes", "7")  # run-only flags may change
    assert ok.returncode == 0


def test_ctrl_c_exits_130_and_says_where_the_partial_result_is(tmp_path):
    out, ck = tmp_path / "o", tmp_path / "c.redax"
    proc = start("dubins.py", "--bits", "8", "--checkpoint", str(ck), "--out", str(out),
                 "--no-progress", "--no-figures")
    wait_for(ck.exists)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=300) == 130
    err = proc.stderr.read()
    assert "the result is partial" in err and str(out / "controller.redax") in err
    assert f"--resume {ck}" in err
    assert load_controller(out / "controller.redax").meta["partial"] is True
    assert not (out / "summary.json").exists()
    # the resumed run ends where an uninterrupted one does
    flags = ["--bits", "8", "--no-progress", "--no-figures", "--episodes", "10"]
    run("dubins.py", *flags, "--resume", str(ck), "--out", str(out))
    run("dubins.py", *flags, "--out", str(tmp_path / "whole"))
    resumed, whole = (json.loads((d / "summary.json").read_text())
                      for d in (out, tmp_path / "whole"))
    for key in ("winning_states", "game_steps", "bdd_nodes", "fixed_point"):
        assert resumed[key] == whole[key], key


def test_nothing_temporary_ever_lives_in_out(tmp_path):
    out = tmp_path / "o"
    proc = start("dubins.py", "--bits", "7", "--out", str(out), "--no-progress",
                 "--max-memory", str(1 << 34), "--episodes", "20")
    seen: set[str] = set()
    while proc.poll() is None:
        if out.is_dir():
            seen.update(os.listdir(out))
        time.sleep(0.005)
    assert proc.returncode == 0, proc.stderr.read()
    assert seen <= RESULT_NAMES and "summary.json" in seen


def test_stale_temporaries_and_staging_are_cleaned_at_resume(tmp_path):
    ck = tmp_path / "ck" / "c.redax"
    run("dubins.py", "--bits", "5", "--checkpoint", str(ck), "--out", str(tmp_path / "o"),
        "--no-progress", "--no-figures", "--episodes", "5")
    dead = int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True, check=True).stdout)
    stale = [ck.parent / f".tmp-{dead}-x1.npz", tmp_path / "o" / f".tmp-{dead}-x2.redax"]
    for p in stale:
        p.write_bytes(b"partial")
    staging = tmp_path / f".o.staging-{dead}"
    staging.mkdir()
    (staging / "controller.redax").write_bytes(b"partial")
    run("dubins.py", "--bits", "5", "--resume", str(ck), "--out", str(tmp_path / "o"),
        "--no-progress", "--no-figures", "--episodes", "5")
    assert not any(p.exists() for p in stale) and not staging.exists()
