"""The `redax` command: `python -m redax_cli`, the console script pyproject declares, and the
scripts as thin callers of the same modules."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib

import pytest

from redax_cli import COMMANDS, main
from tests.scripts.test_dubins_script import ROOT


def _python_m(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "redax_cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


def test_python_m_lists_and_dispatches_the_commands():
    proc = _python_m("--help")
    assert proc.returncode == 0
    for name in COMMANDS:
        assert f"redax {name}" in proc.stdout
    proc = _python_m("dubins", "--help")
    assert proc.returncode == 0 and "usage: redax dubins" in proc.stdout
    assert "--bits" in proc.stdout


def test_an_unknown_command_and_a_bad_flag_are_refused():
    assert main(["boat"]) == 2
    assert main([]) == 2
    proc = _python_m("rollout", "C", "--fps", "0")
    assert proc.returncode == 2 and "error: argument --fps" in proc.stderr


def test_the_console_script_is_declared_and_importable():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        scripts = tomllib.load(fh)["project"]["scripts"]
    assert scripts == {"redax": "redax_cli.main:main"}


def test_the_installed_redax_command_runs_where_installed():
    exe = shutil.which("redax", path=os.path.dirname(sys.executable))
    if exe is None:
        pytest.skip("the redax console script is not installed in this environment "
                    "(pip install -e . installs it)")
    proc = subprocess.run([exe, "lander", "--help"], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0 and "--preset" in proc.stdout


def test_the_scripts_are_thin_callers_of_the_package():
    for script, module in (("dubins.py", "dubins"), ("lunar_lander.py", "lander"),
                           ("rollout.py", "rollout"), ("dubins_patrol.py", "patrol"),
                           ("dubins_sequence.py", "sequence")):
        with open(os.path.join(ROOT, "scripts", script)) as fh:
            text = fh.read()
        assert f"from redax_cli.{module} import main, parse" in text
        assert "sys.path" not in text and len(text.splitlines()) < 15
    for script, module in (("pendulum.py", "pendulum"), ("mountain_car.py", "mountain_car"),
                           ("cartpole.py", "cartpole")):
        with open(os.path.join(ROOT, "scripts", script)) as fh:
            text = fh.read()
        assert f"from redax_cli.{module} import main" in text
        assert "sys.path" not in text and len(text.splitlines()) < 15
