"""The protocol of batched black-box simulators, plus input checks they share.

A simulator advances ``N`` states at once from arbitrary states (no hidden episode state):

    x_{t+1} = f(x_t, u)   applied ``steps`` times with ``u`` held constant (zero-order hold).

States are ``(N, d)`` float64 arrays ordered as ``state_names``; controls are ``(N, m)`` arrays
ordered as ``control_names``. ``state_bounds`` is the ``(d, 2)`` array ``[lower, upper]`` of the
state domain the system is meant to be studied on, ``control_bounds`` the ``(m, 2)`` array of
admissible controls, and ``periodic[i]`` tells whether state ``i`` wraps around (an angle whose
domain is ``[lower, upper)``).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from envs.errors import EnvInputError

__all__ = ["EnvInputError", "Simulator", "as_batch", "check_in_box", "check_steps", "wrap_angle"]


@runtime_checkable
class Simulator(Protocol):
    """A batched, stateless simulator of a discrete-time system ``x+ = f(x, u)``."""

    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    state_bounds: np.ndarray
    control_bounds: np.ndarray
    periodic: tuple[bool, ...]

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        """Return the ``(N, d)`` states after ``steps`` steps from ``states`` under ``controls``."""
        ...


def as_batch(name: str, value: object, width: int, n: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float64 ``(N, width)`` array or raise :class:`EnvInputError`.

    A single row of shape ``(width,)`` is broadcast to ``n`` rows when ``n`` is given.
    """
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] == width and n is not None:
        arr = np.broadcast_to(arr, (n, width))
    if arr.ndim != 2 or arr.shape[1] != width or (n is not None and arr.shape[0] != n):
        want = f"({'N' if n is None else n}, {width})"
        raise EnvInputError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.all(np.isfinite(arr), axis=1)][0]
        raise EnvInputError(f"{name} must be finite, got a row {bad.tolist()}")
    return arr


def check_in_box(
    name: str, arr: np.ndarray, bounds: np.ndarray, names: tuple[str, ...]
) -> None:
    """Raise :class:`EnvInputError` unless every row of ``arr`` lies in the closed ``bounds``."""
    low, high = bounds[:, 0], bounds[:, 1]
    outside = (arr < low) | (arr > high)
    if np.any(outside):
        row, col = np.argwhere(outside)[0]
        raise EnvInputError(
            f"{name}[{row}] has {names[col]}={float(arr[row, col])!r} outside "
            f"[{float(low[col])!r}, {float(high[col])!r}]"
        )


def check_steps(steps: object) -> int:
    """Return ``steps`` as a positive int or raise :class:`EnvInputError`."""
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise EnvInputError(f"steps must be a positive integer, got {steps!r}")
    return int(steps)


def wrap_angle(theta: np.ndarray) -> np.ndarray:
    """Wrap angles into ``[-pi, pi)``: ``((theta + pi) mod 2 pi) - pi``, never returning ``pi``."""
    wrapped = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)
