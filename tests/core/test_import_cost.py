"""`import redax` stays light: the BDD engine `dd` (which pulls networkx), plotting, Gymnasium,
progress bars and process pools are imported where they are used, not by the package itself.

Each check runs in a fresh interpreter, since this test process has imported everything. No
timings are asserted: they depend on the machine."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import pytest

from redax.core.bdd import ENGINE_VARIABLE

HEAVY = ("dd", "networkx", "matplotlib", "gymnasium", "tqdm", "concurrent.futures",
         "multiprocessing", "asyncio", "distributed", "ray")
"""Modules that `import redax` must not import."""


def _imported_after(code: str, engine: str | None = None) -> set[str]:
    """The modules of `HEAVY` that a fresh interpreter has imported after running `code`."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    env = dict(os.environ)
    if engine is not None:
        env[ENGINE_VARIABLE] = engine
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env=env, check=True).stdout
    return set(json.loads(out.splitlines()[-1])) & set(HEAVY)


def test_import_redax_leaves_the_heavy_dependencies_unimported() -> None:
    assert _imported_after("import redax") == set()


def test_every_name_of_redax_all_imports_without_them() -> None:
    code = "import redax\nfor name in redax.__all__:\n    getattr(redax, name)"
    assert _imported_after(code) == set()


_SMALL_OP = """
from redax import DiscreteSet, Manager
m = Manager()
m.register("x", DiscreteSet(16))
m.declare("x", bits=4)
u = m.exist(["x_0"], m.var("x_0") & ~m.var("x_1")) | m.var("x_2")
assert m.count(u, nvars=4) == 12, m.count(u, nvars=4)
"""


@pytest.mark.skipif(importlib.util.find_spec("oxidd") is None, reason="needs redax[oxidd]")
def test_an_oxidd_manager_does_not_import_dd() -> None:
    assert _imported_after(_SMALL_OP, engine="oxidd") == set()


@pytest.mark.parametrize("engine", ["cudd", "autoref"])
def test_a_dd_manager_imports_dd_on_first_use(engine: str) -> None:
    assert "dd" in _imported_after(_SMALL_OP, engine=engine)
