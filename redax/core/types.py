"""Types shared by every stage: JSON data as the files and summaries hold it, and array aliases."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

JSON: TypeAlias = "dict[str, JSON] | list[JSON] | str | int | float | bool | None"
"""A value that `json.dumps` writes and `json.loads` gives back unchanged."""

JSONObject: TypeAlias = "dict[str, JSON]"
"""A JSON object: a summary, a file's metadata, a configuration."""

FloatArray: TypeAlias = npt.NDArray[np.float64]
"""An array of floats: states, inputs, box corners."""

IntArray: TypeAlias = npt.NDArray[np.int64]
"""An array of integers: cell indices, codes."""
