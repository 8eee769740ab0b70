"""Write docs/api.md, the API reference, from the packages' public names and their docstrings.

Usage: ``python scripts/api_reference.py [--check]``. Every name in the `__all__` of `redax`,
`envs`, `controllers` and `redax_cli` is listed with its signature and the first paragraph of
its docstring (classes with their public methods). `--check` writes nothing and exits 1 when
docs/api.md is not what this program writes (tests/scripts/test_api_reference.py runs it).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import sys

PACKAGES = ("redax", "envs", "controllers", "redax_cli")
PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs",
                    "api.md")


def first_paragraph(obj: object) -> str:
    """The docstring's first paragraph on one line ('' without a docstring)."""
    doc = inspect.getdoc(obj) or ""
    return " ".join(doc.split("\n\n", 1)[0].split())


class _Plain(str):
    """An annotation written as it is in the source (no quotes)."""

    def __repr__(self) -> str:
        return str(self)


def signature(obj: object) -> str:
    """The signature with its annotations as written."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return ""
    plain = [q.replace(annotation=_Plain(q.annotation)) if isinstance(q.annotation, str) else q
             for q in sig.parameters.values()]
    ret = sig.return_annotation
    return str(sig.replace(parameters=plain, return_annotation=_Plain(ret)
                           if isinstance(ret, str) else ret))


def entry(name: str, obj: object) -> list[str]:
    """The lines of one public name."""
    if inspect.isclass(obj):
        lines = [f"### class `{name}{signature(obj)}`", "", first_paragraph(obj), ""]
        for attr, member in sorted(vars(obj).items()):
            if attr.startswith("_") and attr != "__call__":
                continue
            if isinstance(member, property):
                lines.append(f"- `{attr}` (property): {first_paragraph(member)}")
            elif isinstance(member, staticmethod | classmethod):
                fn = member.__func__
                lines.append(f"- `{attr}{signature(fn)}`: {first_paragraph(fn)}")
            elif inspect.isfunction(member):
                lines.append(f"- `{attr}{signature(member)}`: {first_paragraph(member)}")
        return [*lines, ""]
    if callable(obj):
        return [f"### `{name}{signature(obj)}`", "", first_paragraph(obj), ""]
    return [f"### `{name}` = `{obj!r}`", ""]


def reference() -> str:
    """The text of docs/api.md."""
    lines = ["# API reference", "",
             "Written by `python scripts/api_reference.py` from the public names (`__all__`) of "
             "each package and their docstrings; a test fails when it is stale.", ""]
    for package in PACKAGES:
        module = importlib.import_module(package)
        lines += [f"## `{package}`", "", first_paragraph(module), ""]
        for name in sorted(module.__all__, key=str.lower):
            lines += entry(name, getattr(module, name))
    text = "\n".join(lines).rstrip() + "\n"
    if " at 0x" in text:
        raise SystemExit("a signature shows a memory address: give its default a repr")
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true",
                   help="exit 1 when docs/api.md is stale instead of writing it")
    args = p.parse_args(argv)
    text = reference()
    if args.check:
        with open(PATH) as fh:
            stale = fh.read() != text
        if stale:
            print(f"{PATH} is stale: run python scripts/api_reference.py", file=sys.stderr)
        return int(stale)
    with open(PATH, "w") as fh:
        fh.write(text)
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
