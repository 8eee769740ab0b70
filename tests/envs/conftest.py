"""Make ``import envs`` mean the project's package, not this test directory.

pytest's default (prepend) import mode puts ``tests/`` on ``sys.path`` (for the top-level
conftest); then ``tests/envs`` would shadow the ``envs`` package as a namespace package.
Importing the real package once, from the project root, pins it in ``sys.modules``.
"""

from __future__ import annotations

import sys
from pathlib import Path

_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)
_stale = sys.modules.get("envs")
if _stale is not None and getattr(_stale, "__file__", None) is None:
    del sys.modules["envs"]  # a namespace package picked up from tests/

import envs  # noqa: E402,F401
