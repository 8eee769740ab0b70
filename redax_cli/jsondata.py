"""Numpy values as plain JSON data."""

from __future__ import annotations

from typing import Any

import numpy as np


def plain(obj: Any) -> Any:
    """`obj` with numpy scalars and arrays (in dicts, lists, tuples) as plain JSON values."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj
