"""The README's automaton-objective example runs and every run visits A, then B."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from tests.scripts.test_readme import ROOT, _readme


def test_objectives_example_runs_and_every_run_visits_a_then_b():
    section = _readme().split("## Objectives from automata")[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=600, check=True,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert out.stdout.strip() == "50/50 runs visited A, then B"
