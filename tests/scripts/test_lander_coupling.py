"""scripts/lander_coupling.py on the grid the README quotes: the invariants under the quantifier
prefixes are ordered as the prefixes are (E u1 E u2 >= A G E u1 in G E u2 >= A u1 E u2 >=
E u2 A u1, fixed u1 in between), and only the chain that chooses the main engine itself has one."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.scripts.test_dubins_script import ROOT


def test_the_invariants_are_ordered_as_their_quantifiers(tmp_path):
    out = tmp_path / "coupling.json"
    subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "lander_coupling.py"),
                    "--bits", "7,6,4,5", "--domain", "0.25", "--steps", "1", "--out", str(out)],
                   check=True, cwd=ROOT, capture_output=True, text=True, timeout=600,
                   env={**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": ROOT})
    m = json.loads(out.read_text())
    cells = {k[len("invariant["):-1]: v["cells"] for k, v in m.items()
             if k.startswith("invariant[") and "cells" in v}
    assert cells["controlled"] >= cells["low-or-high"] >= cells["vertical-first"] >= cells["robust"]
    assert all(cells["controlled"] >= cells[f"u1={c}"] >= cells["robust"] for c in range(4))
    assert cells["controlled"] <= m["touchdown_box_cells"]
    assert cells["controlled"] >= cells["powered"]
    assert cells["controlled"] == 313_250 and cells["powered"] == cells["low-or-high"] == 0
    alt = m["invariant[alternating]"]
    assert cells["robust"] <= alt["cells_descent_step"] <= cells["controlled"]
