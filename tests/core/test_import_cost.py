"""`import redax` stays light: its names load on first use (`redax.EXPORTS`), so numpy, the BDD
engine `dd` (which pulls networkx), plotting, Gymnasium, progress bars and process pools are
imported where they are used, not by the package itself.

Each check runs in a fresh interpreter, since this test process has imported everything. No
timings are asserted: they depend on the machine."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import json
import os
import subprocess
import sys

import pytest

from redax.core.bdd import ENGINE_VARIABLE

HEAVY = ("dd", "networkx", "matplotlib", "gymnasium", "tqdm", "concurrent.futures",
         "multiprocessing", "asyncio", "distributed", "ray")
"""Modules that `import redax` must not import."""


def _imported_after(code: str, engine: str | None = None, watch: tuple[str, ...] = HEAVY
                    ) -> set[str]:
    """The modules of `watch` that a fresh interpreter has imported after running `code`."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    env = dict(os.environ)
    if engine is not None:
        env[ENGINE_VARIABLE] = engine
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env=env, check=True).stdout
    return set(json.loads(out.splitlines()[-1])) & set(watch)


def test_import_redax_leaves_the_heavy_dependencies_unimported() -> None:
    assert _imported_after("import redax", watch=(*HEAVY, "numpy", "redax.core")) == set()


def test_every_name_of_redax_all_imports_without_them() -> None:
    code = "import redax\nfor name in redax.__all__:\n    getattr(redax, name)"
    assert _imported_after(code) == set()


def test_each_lazy_name_is_its_home_modules_object_and_the_typing_imports_agree() -> None:
    import redax

    for module, names in redax.EXPORTS.items():
        home = importlib.import_module(module)
        for name in names:
            assert getattr(redax, name) is getattr(home, name), (module, name)
            assert name in getattr(home, "__all__", names), (module, name)
    assert sorted(redax.__all__) == sorted(n for ns in redax.EXPORTS.values() for n in ns)
    assert set(redax.__all__) <= set(dir(redax))
    # the imports under TYPE_CHECKING, which type checkers read, name the same homes
    tree = ast.parse(inspect.getsource(redax))
    typing_block = next(n for n in tree.body if isinstance(n, ast.If))
    imported = {node.module: tuple(a.name for a in node.names) for node in typing_block.body
                if isinstance(node, ast.ImportFrom)}
    assert imported == redax.EXPORTS
    assert redax.abstraction is importlib.import_module("redax.abstraction")
    with pytest.raises(AttributeError, match="no attribute 'Managr'"):
        redax.Managr  # noqa: B018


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
