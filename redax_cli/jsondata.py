"""Numpy values as plain JSON data, and the parts of JSON data a program reads back."""

from __future__ import annotations

from collections.abc import Mapping
from typing import cast

import numpy as np

from redax.core.types import JSON, JSONObject
from redax.errors import PersistError


def plain(obj: object) -> JSON:
    """`obj` with numpy scalars and arrays (in dicts, lists, tuples) as plain JSON values."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return cast(JSON, obj.item())
    if isinstance(obj, np.ndarray):
        return cast(JSON, obj.tolist())
    return cast(JSON, obj)  # a str, number, bool or None: JSON already


def block(value: object) -> JSONObject:
    """A JSON object inside JSON data (a summary's `closed_loop`, a file's `env_kwargs`)."""
    if not isinstance(value, dict):
        raise PersistError(f"expected a JSON object, got {value!r}")
    return value


def section(value: object) -> Mapping[str, object]:
    """A part of a summary as a program built it (`plain` makes it JSON data): a mapping."""
    if not isinstance(value, Mapping):
        raise TypeError(f"expected a summary's section {{key: value}}, got {value!r}")
    return value


def number(value: object) -> float:
    """A number inside JSON data (a summary's count or rate; numpy's before `plain`)."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise PersistError(f"expected a number, got {value!r}")
    return float(value)
