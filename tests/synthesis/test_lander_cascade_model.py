"""The lander cascade's two models against the identified free flight, frame by frame.

The inner loop is synthesized once (about 10 s); every test flies the identified model
(`redax.models.lander_model.lander_frame`, which agrees with pymunk in flight) with the inner
policy's own rule, and checks what the outer abstraction assumes: the attitude stays in its step's
envelopes, and `DescentModel`'s frame bounds, end box and hull box contain every frame.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controllers.cascade_policy import InnerTable
from envs import paper_to_action
from redax.abstraction.build import abstract
from redax.abstraction.overapprox import SoundBox
from redax.abstraction.samplers import Exhaustive
from redax.core.bdd import Manager
from redax.core.interval import Interval
from redax.models.lander import LANDER_U1
from redax.models.lander_cascade import (
    ATTITUDE_REGION,
    OUTER_FRAMES,
    PY_CEILING,
    REFERENCES,
    START_ATTITUDE,
    SWITCH_SLACK,
    DescentModel,
    attitude_box,
    attitude_problem,
    attitude_system,
    descent_problem,
    side_cost,
    step_bounds,
    tube,
)
from redax.models.lander_model import engine_powers, lander_frame, powers_to_action
from redax.pipeline.cascade import INIT, inner_loop
from redax.pipeline.stages import abstract_problem


@pytest.fixture(scope="module")
def inner():
    mgr = Manager()
    att = attitude_problem(mgr)
    comps = abstract_problem(att, attitude_system(), Exhaustive(), SoundBox(attitude_box))
    refs = {n: tube(r) for n, r in REFERENCES.items()}
    return inner_loop(att, comps, refs, OUTER_FRAMES, cost=side_cost,
                      initial=dict(START_ATTITUDE), slack=SWITCH_SLACK, limits=ATTITUDE_REGION)


def test_the_inner_loop_has_the_prototype_switch_times(inner) -> None:
    frames = {k: s.frames for k, s in inner.steps.items()}
    assert frames[("-a", "0")] == frames[("0", "+a")] == 14
    assert frames[("-a", "+a")] == frames[("+a", "-a")] == 19
    assert frames[(INIT, "0")] == 19
    assert inner.allowed(INIT) == ["0"]  # the reset box reaches +-a in more than 19 frames
    assert all(frames[(r, r)] == 0 for r in REFERENCES)
    mgr = inner.steps["0", "0"].controller.mgr
    for name in REFERENCES:  # each tube is its own invariant: 16 x 64 cells
        assert mgr.count(inner.invariants[name], 19) == 1024


def _fly(step, table: InnerTable, x: np.ndarray, p: float) -> np.ndarray:
    """Frames 0..N of the model from the (M, 6) states x with main power p and the inner rule."""
    frames = [x.copy()]
    for _ in range(len(step.boxes) - 1):
        picks = [table.pick(row[4:6]) for row in x]
        assert min(picks) >= 0  # every attitude is in the controller's winning set
        s = np.array([table.inputs[j]["s"] for j in picks])
        act = powers_to_action(np.full(len(x), p), s)
        x = lander_frame(x, *engine_powers(act))
        frames.append(x.copy())
    return np.stack(frames, axis=1)  # (M, N+1, 6)


def _starts(step, inner, rng: np.random.Generator, m: int) -> np.ndarray:
    """m states: the slow ones spread over the region, the attitude in the step's start set
    (rejection from the start box by the controller's winning cells)."""
    box = inner.initial if step.source == INIT else inner.references[step.source]
    att = []
    table = step.controller
    while len(att) < m:
        th = rng.uniform(*box["theta"], size=4 * m)
        om = rng.uniform(*box["omega"], size=4 * m)
        for a, b in zip(th, om, strict=True):
            if table.is_winning_point([a, b]):
                att.append((a, b))
    att = np.array(att[:m])
    slow = rng.uniform([-0.4, 0.1, -0.3, -0.3], [0.4, 1.2, 0.3, 0.3], size=(m, 4))
    return np.column_stack([slow, att])  # px, py, vx, vy, theta, omega


@pytest.mark.parametrize("key", [("0", "0"), ("-a", "+a"), ("+a", "0"), (INIT, "0")])
def test_attitude_stays_in_the_envelopes_and_descent_in_its_bounds(inner, key) -> None:
    rng = np.random.default_rng(7)
    step = inner.steps[key]
    table = InnerTable(step.controller, side_cost)
    model = DescentModel(inner, list(REFERENCES))
    refs = [*REFERENCES, INIT]
    for p in LANDER_U1:
        x0 = _starts(step, inner, rng, 40)
        frames = _fly(step, table, x0, p)
        for k, box in enumerate(step.boxes):  # the inner envelopes hold on every frame
            assert np.all(frames[:, k, 4] >= box["theta"][0])
            assert np.all(frames[:, k, 4] <= box["theta"][1])
            assert np.all(frames[:, k, 5] >= box["omega"][0])
            assert np.all(frames[:, k, 5] <= box["omega"][1])
        # the outer model's frame bounds: x_k = M_k x_0 + d_k, d_k in [lo, hi]
        slow0 = x0[:, [0, 2, 1, 3]]  # px, vx, py, vy
        pts = Interval(np.column_stack([slow0, np.full(len(x0), refs.index(key[0]))]))
        u = np.column_stack([np.full(len(x0), p), np.full(len(x0),
                                                          float(refs.index(key[1])))])
        lo, hi = model._frames(pts, u)
        real = frames[:, :, [0, 2, 1, 3]]
        assert np.all(real >= lo) and np.all(real <= hi), (key, p)
        end, hull = model.end_box(pts, u), model.hull_box(pts, u)
        last = real[:, -1]
        assert np.all(last >= end.lo[:, :4]) and np.all(last <= end.hi[:, :4])
        assert np.all(end.lo[:, 2] <= real[:, 1:, 2].min(axis=1))  # the lowest frame
        boxes = list(model.frames(model, pts.lo, pts.hi, u, OUTER_FRAMES))  # frames 1..N
        flo = np.stack([b[0][:, :4] for b in boxes], axis=1)
        fhi = np.stack([b[1][:, :4] for b in boxes], axis=1)
        assert np.all(real[:, 1:] >= flo) and np.all(real[:, 1:] <= fhi)
        if model.landing[refs.index(key[0]), list(REFERENCES).index(key[1])]:
            for c in (0, 1, 3):
                assert np.all(hull.lo[:, c] <= real[:, :, c].min(axis=1))
                assert np.all(hull.hi[:, c] >= real[:, :, c].max(axis=1))
        assert step_bounds(step, p).lo.shape == (OUTER_FRAMES + 1, 4)


def test_powers_to_action_is_the_environments_map() -> None:
    p = np.array([0.0, 0.66, 0.83, 1.0, 0.5])
    s = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
    assert np.array_equal(powers_to_action(p, s), paper_to_action(p, s))


def test_a_step_that_may_rise_above_the_ceiling_at_any_frame_blocks(inner) -> None:
    """Ends below the ceiling but passes above it mid-step (rising, then falling back): F_py's
    `hold_within` blocks it; the same step from lower down is not blocked. The F_py interface
    equals the one whose box function blocks every step with a frame above the ceiling."""
    model = DescentModel(inner, list(REFERENCES))
    u = np.array([[0.0, 1.0]])  # engine off for the stay at 0: up, then down
    for py, above in ((1.285, True), (1.0, False)):
        lo = np.array([[0.0, 0.0, py, 0.2, 1.0]])
        hi = np.array([[0.01, 0.01, py + 0.01, 0.21, 1.0]])
        end_lo, end_hi, hull_lo, hull_hi = model.bounds_and_hull(model, lo, hi, u,
                                                                 OUTER_FRAMES, 0)
        assert (hull_hi[0, 2] > PY_CEILING) == above
        assert end_hi[0, 2] < PY_CEILING  # the last frame alone would not tell
        assert end_lo[0, 4] == end_hi[0, 4] == 1.0  # r_next does not block: F_r reads no py
    problem = descent_problem(inner, inner.steps["0", "0"].controller.mgr)
    spec = problem.specs["F_py"]
    assert spec.hold_within == {"py": (-np.inf, PY_CEILING)} and spec.period == OUTER_FRAMES
    assert all(not s.hold_within for n, s in problem.specs.items() if n != "F_py")

    def blocked_above(x: Interval, v: np.ndarray) -> Interval:
        end = model.end_box(x, v)
        top = model._frames(x, v)[1][:, 1:, 2].max(axis=1) > PY_CEILING
        end.lo[top, 2], end.hi[top, 2] = 1e9, 1e9
        return end

    held = abstract(problem.mgr, spec, model, Exhaustive(), model)
    reference = abstract(problem.mgr, replace(spec, period=1, hold_within={}), model,
                         Exhaustive(), SoundBox(blocked_above))
    assert held.meta["held_frame_blocked"] > 0 and held.pred == reference.pred


def test_the_ceiling_is_the_environments_region_top() -> None:
    from envs import REGION

    assert PY_CEILING == REGION[1, 1]


def test_the_reference_component_blocks_only_the_switches_the_inner_loop_refuses(inner) -> None:
    """F_r reads (r, rn) and sees the slow states as hidden, over their whole domains: it
    blocks the two switches from the reset box that take more than 19 frames (init -> +-a)
    and nothing else, whatever the slow states may do."""
    problem = descent_problem(inner, inner.steps["0", "0"].controller.mgr)
    model = DescentModel(inner, list(REFERENCES))
    f_r = abstract(problem.mgr, problem.specs["F_r"], model, Exhaustive(), model)
    assert f_r.meta["samples"] == 12 and f_r.meta["blocked_samples"] == 2
