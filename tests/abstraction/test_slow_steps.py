"""A component whose successors cannot leave their own cell in one step is warned about:
its abstraction lets the state drift a cell a step, faster than the system moves."""

from __future__ import annotations

import warnings

import pytest

from redax import SlowStepWarning
from redax.abstraction.build import InterfaceSpec, sample
from redax.abstraction.overapprox import SoundBox
from redax.abstraction.samplers import Exhaustive
from redax.core.spaces import DynamicCover, EmbeddedGrid

SPACE = DynamicCover(-1.0, 1.0)


def _spec(period: int) -> InterfaceSpec:
    return InterfaceSpec(inputs={"x": (SPACE, 3), "u": EmbeddedGrid(2, -1.0, 1.0)},
                         outputs={"x_next": (SPACE, 3)}, period=period)


def _creep(x, u):
    """x' = x + 0.02 u: a 25th of a cell (cells are 1/4 wide) per step."""
    return x + 0.02 * u


def test_a_creeping_state_is_warned_about_and_holding_longer_silences_it():
    with pytest.warns(SlowStepWarning, match=r"x_next: in one step \(1 simulator steps\) a "
                      r"successor moves at most 0.08 of a cell 0.25 wide"):
        one = sample(_spec(1), None, Exhaustive(), SoundBox(_creep))
    assert one.meta["cells_per_step"]["x_next"] == pytest.approx(0.08)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SlowStepWarning)
        held = sample(_spec(15), None, Exhaustive(), SoundBox(_creep))  # 0.3: 1.2 cells a step
    assert held.meta["cells_per_step"]["x_next"] == pytest.approx(1.2)
