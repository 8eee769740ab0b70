"""The packages import one way: no circles, counting imports inside functions and under
TYPE_CHECKING (scripts/import_graph.py), and the stage folders of redax stack in one order."""

from __future__ import annotations

import importlib.util
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STAGES = ("redax.errors", "redax.version", "redax.core", "redax.files", "redax.abstraction",
          "redax.synthesis", "redax.pipeline", "redax.export", "redax.models")
"""redax's stage folders from the ground up: each imports only stages before it."""


def _graph_module():
    spec = importlib.util.spec_from_file_location(
        "import_graph", os.path.join(ROOT, "scripts", "import_graph.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_circles_in_the_packages():
    ig = _graph_module()
    assert ig.circles(ig.graph()) == []


def test_redax_stages_import_only_lower_stages():
    ig = _graph_module()
    for (a, b), _ in ig.stage_edges(ig.graph()).items():
        if a in STAGES and b in STAGES:
            assert STAGES.index(b) < STAGES.index(a), f"{a} imports {b}"


def test_envs_never_imports_redax_or_controllers():
    ig = _graph_module()
    for module, targets in ig.graph().items():
        if module.split(".")[0] == "envs":
            assert not {t for t in targets if t.split(".")[0] in ("redax", "controllers")}, module


def _write(root, files: dict[str, str]) -> None:
    for path, text in files.items():
        full = root / path
        full.parent.mkdir(parents=True, exist_ok=True)
        full.write_text(text)


def test_a_circle_through_a_function_and_type_checking_is_found(tmp_path):
    ig = _graph_module()
    _write(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/a.py": "def f():\n    from pkg.b import g\n    return g\n",
        "pkg/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import c\n",
        "pkg/c.py": "from . import a\n",
        "pkg/d.py": "import pkg.a\n",
    })
    edges = ig.graph(str(tmp_path), ["pkg"])
    assert edges["pkg.d"] == {"pkg.a"}
    assert ig.circles(edges) == [["pkg.a", "pkg.b", "pkg.c"]]


def test_a_package_init_that_imports_its_importer_is_a_circle(tmp_path):
    ig = _graph_module()
    _write(tmp_path, {
        "pkg/__init__.py": "from pkg.sub.x import X\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/x.py": "X = 1\n",
        "pkg/y.py": "from pkg import X\n",
        "pkg/sub/z.py": "from pkg.y import X\n",
    })
    edges = ig.graph(str(tmp_path), ["pkg"])
    assert "pkg" in edges["pkg.y"]  # named explicitly: the package's __init__ runs it
    assert ig.circles(edges) == []
    _write(tmp_path, {"pkg/sub/__init__.py": "from pkg.sub.z import X\n",
                      "pkg/sub/x.py": "from pkg.y import X\n"})
    assert ig.circles(ig.graph(str(tmp_path), ["pkg"])) == [
        ["pkg", "pkg.sub", "pkg.sub.x", "pkg.sub.z", "pkg.y"]]
