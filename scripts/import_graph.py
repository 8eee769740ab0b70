"""The import graph of the project's packages, and its circles.

Every import counts: at the top of a module, inside functions, and under ``TYPE_CHECKING``,
because each is a dependency of the design even where Python tolerates it. Importing
``a.b.c`` runs ``a/__init__.py`` and ``a/b/__init__.py`` first, so a module also depends on
every package above what it imports (its own packages only where it names them). A circle is a
strongly connected set of two or more modules; the stages stack one way when there is none.

    python scripts/import_graph.py            # the circles, exit 1 if there is one
    python scripts/import_graph.py --stages   # imports between redax's stage folders
"""

from __future__ import annotations

import argparse
import ast
import os
import sys
from collections import Counter
from collections.abc import Iterable

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("redax", "envs", "controllers", "redax_cli")


def modules(root: str = ROOT, packages: Iterable[str] = PACKAGES) -> dict[str, str]:
    """Dotted module name -> file, for every ``.py`` file of the packages."""
    found = {}
    for package in packages:
        for folder, _, files in os.walk(os.path.join(root, package)):
            for name in files:
                if name.endswith(".py"):
                    path = os.path.join(folder, name)
                    parts = os.path.relpath(path, root)[:-3].split(os.sep)
                    found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _parents(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts) + 1)]


def _imported(module: str, path: str, known: set[str]) -> set[str]:
    """The known modules that ``module`` imports, with the packages above each."""
    package = module if path.endswith("__init__.py") else module.rpartition(".")[0]
    named = set()
    for node in ast.walk(ast.parse(open(path).read(), path)):
        if isinstance(node, ast.Import):
            named.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                named.add(sub if sub in known else base)
    above = set(_parents(module))
    return {p for n in named for p in _parents(n)
            if p in known and p != module and (p == n or p not in above)}


def graph(root: str = ROOT, packages: Iterable[str] = PACKAGES) -> dict[str, set[str]]:
    """Module -> the modules it depends on (see the module docstring)."""
    found = modules(root, packages)
    return {m: _imported(m, path, set(found)) for m, path in found.items()}


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected sets of two or more modules (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def stage_of(module: str) -> str:
    """``redax.synthesis.games`` -> ``redax.synthesis``; ``redax.errors`` is its own; other
    packages are one stage each."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "redax" and len(parts) > 1 else parts[0]


def stage_edges(edges: dict[str, set[str]]) -> Counter[tuple[str, str]]:
    """How many module imports run from one stage folder to another."""
    return Counter((stage_of(m), stage_of(t)) for m, ts in edges.items() for t in ts
                   if stage_of(m) != stage_of(t))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stages", action="store_true",
                        help="print the imports between stage folders")
    args = parser.parse_args(argv)
    edges = graph()
    if args.stages:
        for (a, b), n in sorted(stage_edges(edges).items()):
            print(f"{a} -> {b}: {n}")
    found = circles(edges)
    for component in found:
        print(f"circle of {len(component)}: {', '.join(component)}")
    print(f"{len(edges)} modules, {sum(map(len, edges.values()))} imports, "
          f"{len(found)} circles")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
