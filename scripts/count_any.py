"""Count `Any` in the public signatures of the project's packages.

A public signature is a module-level function whose name has no leading underscore, or a method
(public, or `__init__`) of a class whose name has none. Each parameter or return annotation
whose text mentions `Any` counts once.

    python scripts/count_any.py          # the total, and the count per file
    python scripts/count_any.py --list   # every annotation counted, file:line
"""

from __future__ import annotations

import argparse
import ast
import os
import sys
from collections.abc import Iterator

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("redax", "envs", "controllers", "redax_cli")

Function = ast.FunctionDef | ast.AsyncFunctionDef


def _public_functions(tree: ast.Module) -> Iterator[Function]:
    for node in tree.body:
        if isinstance(node, Function) and not node.name.startswith("_"):
            yield node
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            yield from (m for m in node.body if isinstance(m, Function)
                        and (not m.name.startswith("_") or m.name == "__init__"))


def _annotations(fn: Function) -> Iterator[tuple[str, ast.expr]]:
    a = fn.args
    for arg in (*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg):
        if arg is not None and arg.annotation is not None:
            yield arg.arg, arg.annotation
    if fn.returns is not None:
        yield "return", fn.returns


def any_annotations(path: str) -> list[tuple[int, str, str]]:
    """(line, function, parameter) of every counted annotation of one file."""
    with open(path) as fh:
        tree = ast.parse(fh.read(), path)
    return [(ann.lineno, fn.name, name) for fn in _public_functions(tree)
            for name, ann in _annotations(fn) if "Any" in ast.unparse(ann)]


def count(root: str = ROOT) -> dict[str, list[tuple[int, str, str]]]:
    """File (relative to `root`) -> its counted annotations, for the files that have some."""
    found = {}
    for package in PACKAGES:
        for folder, _, files in os.walk(os.path.join(root, package)):
            for name in sorted(files):
                if name.endswith(".py"):
                    path = os.path.join(folder, name)
                    hits = any_annotations(path)
                    if hits:
                        found[os.path.relpath(path, root)] = hits
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="print every annotation counted")
    args = parser.parse_args(argv)
    found = count()
    for path, hits in sorted(found.items(), key=lambda kv: -len(kv[1])):
        print(f"{len(hits):4d}  {path}")
        if args.list:
            for line, fn, name in hits:
                print(f"        {path}:{line} {fn}({name})")
    print(f"{sum(map(len, found.values()))} annotations mention Any in public signatures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
