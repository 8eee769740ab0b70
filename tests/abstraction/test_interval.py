"""Interval arithmetic encloses the image of every point of its boxes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax.core.interval import Interval, cos, monotone, power, reciprocal, sin, stack, wrap
from redax.errors import SpaceError

finite = st.floats(-50, 50, allow_nan=False)


@st.composite
def boxes(draw, size: int = 6):
    a = np.array(draw(st.lists(finite, min_size=size, max_size=size)))
    w = np.array(draw(st.lists(st.floats(0, 20), min_size=size, max_size=size)))
    return Interval(a, a + w)


def points(box: Interval, rng: np.random.Generator, k: int = 64) -> np.ndarray:
    t = rng.uniform(0, 1, (k, *box.lo.shape))
    t[0], t[1] = 0.0, 1.0  # the endpoints themselves
    return np.clip(box.lo + t * (box.hi - box.lo), box.lo, box.hi)


@settings(max_examples=60)
@given(boxes(), boxes(), st.integers(0, 2**32 - 1))
def test_arithmetic_encloses(x, y, seed):
    rng = np.random.default_rng(seed)
    px, py = points(x, rng), points(y, rng)
    for op, f in [("add", lambda a, b: a + b), ("sub", lambda a, b: a - b),
                  ("mul", lambda a, b: a * b)]:
        box = f(x, y)
        assert np.all(box.contains(f(px, py))), op
    assert np.all((-x).contains(-px))
    assert np.all((2.5 * x + 1.0).contains(2.5 * px + 1.0))
    assert np.all((1.0 - x).contains(1.0 - px))


@settings(max_examples=80)
@given(boxes(), boxes(), st.integers(0, 2**32 - 1))
def test_division_encloses(x, y, seed):
    """X / Y and 1 / Y contain every quotient of their points, including divisors next to 0
    and boxes with 0 as an end or inside (unbounded there)."""
    rng = np.random.default_rng(seed)
    px, py = points(x, rng), points(y, rng)
    with np.errstate(divide="ignore", invalid="ignore"):
        for box, value in [(x / y, px / py), (1.0 / y, 1.0 / py), (reciprocal(y), 1.0 / py),
                           (x / 3.0, px / 3.0)]:
            finite = np.isfinite(value)  # 0 / 0 has no value; a / 0 is an unbounded end
            assert np.all(box.contains(value) | ~finite)
    edge = Interval(np.array([0.0, -1.0, -1.0, 0.0, 2.0, -3.0]),
                    np.array([1.0, 0.0, 1.0, 0.0, 4.0, -2.0]))
    r = reciprocal(edge)
    assert r.lo[0] <= 1.0 and r.hi[0] == np.inf and r.lo[1] == -np.inf and r.hi[1] >= -1.0
    assert r.lo[2] == -np.inf and r.hi[2] == np.inf and r.lo[3] == -np.inf and r.hi[3] == np.inf
    assert r.lo[4] <= 0.25 <= 0.5 <= r.hi[4] and r.lo[5] <= -0.5 and -1 / 3 <= r.hi[5]


@settings(max_examples=80)
@given(boxes(), st.sampled_from([0, 1, 2, 3, 4, 5, -1, -2, 0.5, 1.5, -0.5]),
       st.integers(0, 2**32 - 1))
def test_powers_enclose(x, n, seed):
    """X ** n contains p ** n for every point p: odd, even (0 where 0 is inside), negative
    integer and real powers (these on x >= 0 only)."""
    if float(n) != int(n):
        x = Interval(np.abs(x.lo), np.abs(x.lo) + x.width)
    rng = np.random.default_rng(seed)
    px = points(x, rng)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.power(px, n)
    box = x ** n
    assert np.all(box.contains(value) | ~np.isfinite(value)), n
    if float(n) == int(n) and n >= 0 and n % 2 == 0:
        assert np.all(box.lo >= 0)


def test_real_power_of_a_negative_box_is_refused():
    with pytest.raises(SpaceError, match=r"x \*\* 0.5 needs x >= 0"):
        power(Interval(np.array([-1.0]), np.array([1.0])), 0.5)


@settings(max_examples=80)
@given(boxes(), st.integers(0, 2**32 - 1))
def test_trig_encloses(x, seed):
    px = points(x, np.random.default_rng(seed), 256)
    s, c = sin(x), cos(x)
    assert np.all(s.contains(np.sin(px))) and np.all(c.contains(np.cos(px)))
    assert np.all(s.lo >= -1) and np.all(s.hi <= 1)


def test_trig_extrema_inside_the_box():
    x = Interval(np.array([0.0, 1.0, 3.0, -0.1]), np.array([np.pi, 1.2, 10.0, 0.1]))
    s, c = sin(x), cos(x)
    assert s.hi[0] == 1.0 and s.lo[0] <= 1e-15  # pi/2 inside: the maximum
    assert s.lo[2] == -1.0 and s.hi[2] == 1.0  # more than a turn
    assert c.hi[3] == 1.0 and c.lo[3] == pytest.approx(np.cos(0.1), abs=1e-12)
    assert s.hi[1] == pytest.approx(np.sin(1.2), abs=1e-12)  # monotone piece: endpoints


@settings(max_examples=40)
@given(boxes(), st.integers(0, 2**32 - 1))
def test_monotone_encloses(x, seed):
    px = points(x * 0.1, np.random.default_rng(seed))
    assert np.all(monotone(np.exp, x * 0.1).contains(np.exp(px)))
    assert np.all(monotone(lambda v: -v**3, x * 0.1, increasing=False).contains(-px**3))


@settings(max_examples=40)
@given(boxes())
def test_wrap_is_a_shift_by_whole_periods(x):
    w = wrap(x, -np.pi, np.pi)
    k = (x.lo - w.lo) / (2 * np.pi)
    short = x.width < 2 * np.pi
    assert np.all((w.lo[short] >= -np.pi - 1e-12) & (w.lo[short] < np.pi + 1e-12))
    assert np.allclose(k[short], np.round(k[short]), atol=1e-9)
    assert np.allclose(w.width[short], x.width[short])
    assert np.all(w.lo[~short] == -np.pi) and np.all(w.hi[~short] == np.pi)


def test_columns_and_stack_round_trip():
    x = Interval(np.zeros((4, 3)), np.ones((4, 3)) * np.arange(1, 4))
    y = stack([x[:, 2], x[:, 0]], axis=1)
    assert y.lo.shape == (4, 2) and np.all(y.hi[:, 0] == 3.0) and np.all(y.hi[:, 1] == 1.0)
    assert np.allclose(x.mid[0], [0.5, 1.0, 1.5])


def test_empty_interval_is_refused():
    with pytest.raises(SpaceError):
        Interval(1.0, 0.0)
