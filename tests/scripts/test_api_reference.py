"""docs/api.md stays what scripts/api_reference.py writes from the packages' docstrings."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.scripts.test_dubins_script import ROOT


def test_the_api_reference_is_current():
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "api_reference.py"),
                           "--check"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_every_public_name_is_in_it():
    import controllers
    import envs
    import redax
    import redax_cli

    with open(os.path.join(ROOT, "docs", "api.md")) as fh:
        text = fh.read()
    for package in (redax, envs, controllers, redax_cli):
        assert f"## `{package.__name__}`" in text
        for name in package.__all__:
            assert f"`{name}" in text, name
