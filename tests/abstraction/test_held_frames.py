"""Safety on every held frame: a held input is allowed only where every frame of the hold
stays in the safe box. Checked against a brute-force solver on random 1-D affine systems whose
end states can be safe while their middle frames are not, and for each over-approximator's hull
of the frames. The abstraction checks the end frame too; the brute force leaves the end to the
game (its successors must be winning cells, inside the safe box), and the two agree."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import ControllerError, SpaceError, UnknownVariableError
from redax.abstraction.build import InterfaceSpec, meeting_ranges, sample
from redax.abstraction.overapprox import Empirical, GrowthBound, SoundBox
from redax.abstraction.samplers import Exhaustive
from redax.core.interval import Interval
from redax.core.spaces import DynamicCover, EmbeddedGrid
from redax.pipeline.system import Control, Enclosure, Safety, State, synthesize_controller

BITS = 4
"""x in [-1, 1] on 16 cells of width 1/8."""


def affine(a: list[float], b: list[float]):
    """The box function of `x -> a[u] x + b[u]` (exact on these dyadic numbers)."""
    a_, b_ = np.array(a), np.array(b)

    def fn(x: Interval, u: np.ndarray) -> Interval:
        k = u[:, 0].astype(int)
        s, t = a_[k][:, None], b_[k][:, None]
        lo, hi = s * x.lo + t, s * x.hi + t
        return Interval(np.minimum(lo, hi), np.maximum(lo, hi))

    return fn


def brute_force(a: list[float], b: list[float], period: int, safe: tuple[float, float]
                ) -> dict[int, set[int]]:
    """The explicit safety game: cell -> allowed controls on the greatest fixed point. A pair
    (cell, u) is allowed when its frames 1 .. period-1 stay in `safe`, its end box stays in
    the domain, and every cell meeting the end box is still winning."""
    space = DynamicCover(-1.0, 1.0)
    n = space.ncells(BITS)
    lo, hi = space.cell_bounds(np.arange(n), BITS)
    succ: dict[tuple[int, int], set[int] | None] = {}
    for i in range(n):
        for u in range(len(a)):
            flo, fhi, held = lo[i], hi[i], True
            for frame in range(1, period + 1):
                ends = (a[u] * flo + b[u], a[u] * fhi + b[u])
                flo, fhi = min(ends), max(ends)
                if frame < period and not (safe[0] <= flo and fhi <= safe[1]):
                    held = False
            first, last, ok = meeting_ranges(space, BITS, np.array([flo]), np.array([fhi]))
            succ[i, u] = set(range(int(first[0]), int(last[0]) + 1)) if held and ok[0] else None
    win = {i for i in range(n) if safe[0] <= lo[i] and hi[i] <= safe[1]}
    while True:
        keep = {i for i in win if any(succ[i, u] is not None and succ[i, u] <= win
                                      for u in range(len(a)))}
        if keep == win:
            break
        win = keep
    return {i: {u for u in range(len(a)) if succ[i, u] is not None and succ[i, u] <= win}
            for i in win}


def solve(a: list[float], b: list[float], period: int, safe: tuple[float, float]):
    return synthesize_controller([State("x", -1.0, 1.0, bits=BITS)],
                                 [Control("u", tuple(float(k) for k in range(len(a))))],
                                 Enclosure(affine(a, b)), Safety({"x": safe}), period=period,
                                 progress=False, executor="serial")


def allowed_by_cell(sol) -> dict[int, set[int]]:
    space = DynamicCover(-1.0, 1.0)
    lo, hi = space.cell_bounds(np.arange(space.ncells(BITS)), BITS)
    ctrl = sol.controller
    out = {}
    for i, c in enumerate(0.5 * (lo + hi)):
        try:
            out[i] = {int(u["u"]) for u in ctrl.allowed_inputs_point([float(c)])}
        except ControllerError:  # outside the winning set
            pass
    return out


def test_a_flip_safe_at_the_end_of_the_hold_but_not_in_its_middle():
    """u = 1 is x -> 1/2 - x, whose two frames end where they started (x), with the middle
    frame 1/2 - x outside safe = [0, 1] wherever x > 1/2; u = 0 contracts to 1/2. Held for 2
    frames, u = 1 is allowed on cells 9..15 when only the end counts (the end box x, closed,
    meets the neighbours of its cell, which for cell 8 is the unsafe cell 7) and on cells 9..11
    (x <= 1/2) when every frame counts."""
    a, b, safe = [0.5, -1.0], [0.25, 0.5], (0.0, 1.0)
    both = {9, 10, 11}
    expected = {i: {0, 1} if i in both else {0} for i in range(8, 16)}
    assert brute_force(a, b, 2, safe) == expected
    held = solve(a, b, 2, safe)
    assert allowed_by_cell(held) == expected
    # blocked by a frame: u = 1 on x > 1/2 (the middle) and x < 0 (the end), 12 cells;
    # u = 0 on x < -1/2 (the middle), 4 cells
    meta = held.interfaces["F"].meta
    assert meta["held_frame_blocked"] == 16 and meta["hold_within"] == {"x": [0.0, 1.0]}
    end_only = synthesize_controller([State("x", -1.0, 1.0, bits=BITS)],
                                     [Control("u", (0.0, 1.0))], Enclosure(affine(a, b)),
                                     Safety({"x": safe}), period=2, progress=False,
                                     executor="serial", hold_frames=False)
    assert allowed_by_cell(end_only) == {i: {0, 1} if i > 8 else {0} for i in range(8, 16)}


@settings(max_examples=40, deadline=None)
@given(a=st.lists(st.sampled_from([-1.0, -0.5, 0.5, 1.0]), min_size=2, max_size=3),
       b=st.lists(st.integers(-8, 8).map(lambda k: k / 16), min_size=3, max_size=3),
       period=st.integers(1, 4),
       face=st.tuples(st.integers(-16, 16), st.integers(-16, 16)))
def test_held_safety_equals_brute_force(a, b, period, face):
    """Random affine frames x -> a_u x + b_u, random periods and safe boxes (faces on 1/16):
    the allowed inputs of the held-frame safety game are those of the explicit game."""
    safe = (min(face) / 16, max(face) / 16)
    b = b[: len(a)]
    assert allowed_by_cell(solve(a, b, period, safe)) == brute_force(a, b, period, safe)


SPACE = DynamicCover(-1.0, 1.0)


def _spec(period: int, hold: dict) -> InterfaceSpec:
    return InterfaceSpec(inputs={"x": (SPACE, BITS), "u": EmbeddedGrid(2, 0.0, 1.0)},
                         outputs={"x_next": (SPACE, BITS)}, period=period, hold_within=hold)


def test_hull_of_each_overapproximator_holds_the_frames():
    """SoundBox, GrowthBound and Empirical: the hull of frames 1..period-1 contains the
    frames of points simulated one step at a time, and the end box the last frame."""
    rng = np.random.default_rng(1)
    lo = rng.uniform(-0.5, 0.4, (50, 1))
    hi = lo + 0.1
    u = np.zeros((50, 1))

    def f(x: np.ndarray, v: np.ndarray) -> np.ndarray:  # x' = -x: a rotation of the line
        return -x

    class Line:
        state_names, control_names = ("x",), ("u",)
        state_bounds, control_bounds = np.array([[-1.0, 1.0]]), np.array([[0.0, 1.0]])
        periodic = (False,)

        def step(self, x, v, steps=1):
            for _ in range(steps):
                x = 0.9 * x + 0.05
            return x

    methods = [(SoundBox(lambda x, v: x * 0.9 + 0.05), lambda x: 0.9 * x + 0.05),
               (Empirical(k=4), lambda x: 0.9 * x + 0.05),
               (GrowthBound(f, np.zeros((1, 1)), tau=0.3), lambda x: x * np.exp(-0.3))]
    points = lo + rng.uniform(0, 1, (50, 8)) * (hi - lo)
    for method, frame in methods:
        end_lo, end_hi, hull_lo, hull_hi = method.bounds_and_hull(Line(), lo, hi, u, 4, 0)
        assert np.array_equal(np.stack(method.bounds(Line(), lo, hi, u, 4, 0)),
                              np.stack([end_lo, end_hi]))
        x = points
        frames = []
        for _ in range(4):
            x = frame(x)
            frames.append(x)
        middle = np.concatenate(frames[:3], axis=1)
        assert np.all(hull_lo[:, :1] <= middle.min(axis=1, keepdims=True) + 1e-12), method
        assert np.all(middle.max(axis=1, keepdims=True) <= hull_hi[:, :1] + 1e-12), method
        assert np.all((end_lo <= frames[3].min(axis=1, keepdims=True) + 1e-12)
                      & (frames[3].max(axis=1, keepdims=True) <= end_hi + 1e-12)), method
        one = method.bounds_and_hull(Line(), lo, hi, u, 1, 0)
        assert np.all(one[2] == np.inf) and np.all(one[3] == -np.inf)  # no middle frame


def test_bad_hold_boxes_name_the_problem():
    fn = SoundBox(lambda x, v: x)
    with pytest.raises(UnknownVariableError, match=r"hold_within names \['y'\]"):
        sample(_spec(2, {"y": (0.0, 1.0)}), None, Exhaustive(), fn)
    with pytest.raises(SpaceError, match="empty interval"):
        sample(_spec(2, {"x": (1.0, 0.0)}), None, Exhaustive(), fn)

    class EndOnly:
        label, sound = "end-only", True

        def bounds(self, system, lo, hi, u, period, seed):
            return lo, hi

    with pytest.raises(SpaceError, match="no hull of the intermediate frames"):
        sample(_spec(2, {"x": (0.0, 1.0)}), None, Exhaustive(), EndOnly())
    sample(_spec(1, {"x": (0.0, 1.0)}), None, Exhaustive(), EndOnly())  # one frame: the end box


@pytest.mark.filterwarnings("ignore::redax.errors.SlowStepWarning")  # the identity stays put
def test_the_end_frame_is_held_too():
    """Period 1, the identity, `hold_within` x in [0, 1/2]: only the 4 cells inside it keep
    their 2 inputs; the 12 others are blocked by their one (end) frame."""
    s = sample(_spec(1, {"x": (0.0, 0.5)}), None, Exhaustive(), SoundBox(lambda x, v: x))
    assert s.meta["held_frame_blocked"] == 24 and int(s.ok.sum()) == 8
