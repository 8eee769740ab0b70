"""The lunar lander as a cascade: an inner attitude loop and an outer descent loop.

Inner loop, one frame per step: the attitude `(theta, omega)` is autonomous under the side
power `s` (`redax.models.lander_model`):

    omega+ = omega + s (K0 + K1 sin^2 theta)        theta+ = theta + H omega+

It tracks references `r` in REFERENCES, each with the tube `|theta - r| <= 1/128`,
`|omega| <= 1/32` (`redax.pipeline.cascade`).

Outer loop, one step of N frames: the state `(px, vx, py, vy)` and the current reference `r`
(or INIT after a reset), the controls main power `u1` (held for the N frames) and the next
reference `rn`. Over k frames of a step the free flight is affine in the start state,

    vx_k = vx_0 + sum_{j<k} ax_j        px_k = px_0 + A k vx_0 + A sum_{j<k} (k - j) ax_j
    vy_k = vy_0 + sum_{j<k} ay_j        py_k = py_0 + B k vy_0 + B sum_{j<k} (k - j) ay_j

with `ax_j = C p sin th_j + D s_j cos th_j` and `ay_j = E p cos th_j + F s_j sin th_j + G`.
The attitude frames `th_j` lie in the inner step's envelopes. The side push is bounded through
the impulse that turns the lander: `D s cos th = dw * rho(th)` with `dw` the frame's change of
omega and `rho(th) = D cos th / (K0 + K1 sin^2 th)`, so, with `rho` in `rho_mid +- rho_half`
over the step's envelopes,

    sum_{j<k} D s_j cos th_j          in rho_mid (w_k - w_0) +- rho_half sum_{j<k} |dw_j|
    sum_{j<k} (k - j) D s_j cos th_j  in rho_mid ((th_k - th_0) / H - k w_0)
                                         +- rho_half sum_{j<k} (k - j) |dw_j|

(`sum_{j<k} (k-j) dw_j = sum_{i=1..k} w_i - k w_0` and `th_i = th_{i-1} + H w_i`).

Ceiling: a step that may rise above PY_CEILING at any frame blocks (the environment ends the
episode there, so every frame of the step must stay below it, not only the last): the F_py
spec's `hold_within`, which `redax.abstraction.build.sample` checks on every frame of
`DescentModel.frames`, as it checks a held input's frames for any system.

Touchdown: the abstraction is free flight with `py` below the ground. The step's `py` output
is `[min_k low(py_k), high(py_N)]`, so a step that dips below the ground at any frame meets the
below-ground cells. Where a step may touch down (its `py` output meets a cell at or below
CONTACT_HEIGHT), the `px`, `vx` and `vy` outputs are their hulls over all frames `0..N` of the
step, so the state at the contact frame (and the frame before it, whose speed the environment
checks) lies in the output box. A touchdown is a target only with the attitude envelope of its
step inside the landing box.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from redax.abstraction.build import Signature, abstract
from redax.abstraction.overapprox import (
    Boxes,
    FrameByFrame,
    Hull,
    SoundBox,
    SystemShape,
    end_and_hull,
)
from redax.abstraction.samplers import Exhaustive
from redax.core.bdd import Manager, default_engine
from redax.core.interface import Interface
from redax.core.interval import Interval, cos, sin, square, stack
from redax.errors import SpaceError, SynthesisError
from redax.models.lander import LANDER_U1, LANDING_TARGET
from redax.models.lander_model import (
    K0,
    K1,
    MODEL_PAD,
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
    engine_powers,
    lander_frame,
    powers_to_action,
)
from redax.pipeline.cascade import INIT, InnerLoop, Step, inner_loop
from redax.pipeline.problem import Problem
from redax.pipeline.stages import abstract_problem, predecessor
from redax.pipeline.system import Component, Control, Reach, Safety, State, build_problem
from redax.synthesis.games import GameResult, IterationRecord, ReachAvoidGame
from redax.synthesis.reachability import Box

ATTITUDE_BITS = {"theta": 9, "omega": 10}
ATTITUDE_REGION = {"theta": (-0.25, 0.25), "omega": (-0.5, 0.5)}
SIDE_POWERS = (-1.0, -0.5, 0.0, 0.5, 1.0)
TILT = 1.0 / 16.0
REFERENCES = {"-a": -TILT, "0": 0.0, "+a": TILT}
TUBE = {"theta": 1.0 / 128.0, "omega": 1.0 / 32.0}
"""Half-widths of a reference's tube: |theta - r| <= 1/128, |omega| <= 1/32."""
SWITCH_SLACK = {"theta": 1.0 / 32.0, "omega": 11.0 / 32.0}
"""A switch stays within the hull of its two boxes widened by this: |omega| <= 3/8."""
OUTER_FRAMES = 19
DESCENT_REGION = {"px": (-0.5, 0.5), "vx": (-0.5, 0.5), "py": (-0.1875, 1.3125),
                  "vy": (-0.4375, 0.5625)}
DESCENT_BITS = {"px": 7, "vx": 6, "py": 6, "vy": 6}
PY_CEILING = 1.3
"""The top of the environment's region (`redax/LunarLander-v0` ends an episode above it)."""
DESCENT_ORDER = ("u1", "r", "rn", "vy", "py", "vx", "px")
"""The outer game's variable groups, top first: of five orders measured over its first eight
steps this one was fastest (0.6 s for the eighth, against 1.3-3.9 s)."""
CONTACT_HEIGHT = 1.0 / 64.0
"""A frame at or below this height may touch the ground: a foot 20 px out sinks 0.007 per
0.07 rad of tilt, and pymunk reports contacts a little before the shapes meet."""
_BLOCK = 1e9  # an output far outside every domain: the sample blocks
_ROUNDING = 1e-13  # covers the few float operations of x_k = M_k x_0 + d_k


def tube(r: float) -> dict[str, tuple[float, float]]:
    """The tube of reference r."""
    return {"theta": (r - TUBE["theta"], r + TUBE["theta"]), "omega": (-TUBE["omega"],
                                                                        TUBE["omega"])}


def attitude_box(x: Interval, u: np.ndarray) -> Interval:
    """One frame's enclosure of the attitude `(theta, omega)` under side powers `u` (N, 1)."""
    th, om = x[:, 0], x[:, 1]
    om2 = om + Interval(u[:, 0]) * (K0 + K1 * square(sin(th)))
    out = stack([th + H * om2, om2], axis=1)
    return Interval(out.lo - MODEL_PAD, out.hi + MODEL_PAD)


def side_cost(u: Mapping[str, float]) -> float:
    """The inner rule's preference: the least side power."""
    return abs(float(u["s"]))


@dataclass(frozen=True)
class StepBounds:
    """The disturbance of one outer step kind at frames k = 0..N: `x_k = M_k x_0 + d_k`, with
    `d_k` in `[lo[k], hi[k]]` per column (px, vx, py, vy)."""

    lo: np.ndarray
    hi: np.ndarray


def _rho(theta: tuple[float, float]) -> tuple[float, float]:
    """`rho_mid`, `rho_half` of `D cos th / (K0 + K1 sin^2 th)` over an interval of theta: the
    magnitude falls as |theta| grows (cos falls, |K0 + K1 sin^2| grows)."""
    lo, hi = theta
    small = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))
    big = max(abs(lo), abs(hi))
    vals = [D * np.cos(t) / (K0 + K1 * np.sin(t) ** 2) for t in (small, big)]
    a, b = min(vals), max(vals)
    pad = 1e-9 * abs(a) + 1e-15
    return (a + b) / 2, (b - a) / 2 + pad


def step_bounds(step: Step, p: float) -> StepBounds:
    """The disturbance of an outer step flying `step` of the inner loop at main power p."""
    n = len(step.boxes) - 1
    th = Interval(np.array([b["theta"][0] for b in step.boxes]),
                  np.array([b["theta"][1] for b in step.boxes]))
    om = Interval(np.array([b["omega"][0] for b in step.boxes]),
                  np.array([b["omega"][1] for b in step.boxes]))
    s_mag = np.array([max(abs(v) for v in b.get("s", (0.0, 0.0))) for b in step.inputs])
    s = Interval(-s_mag, s_mag)
    sn, cs = sin(th), cos(th)
    dw = s_mag * np.abs(K0 + K1 * square(sn).hi)  # |dw_j| bound
    rho_mid, rho_half = _rho((float(th.lo.min()), float(th.hi.max())))
    main_x = Interval(C * p) * sn  # (N+1,) per frame j
    ay = Interval(E * p) * cs + Interval(F) * s * sn + G
    cols_lo, cols_hi = np.zeros((n + 1, 4)), np.zeros((n + 1, 4))
    for k in range(1, n + 1):
        w = np.arange(k, 0, -1, dtype=float)  # (k - j) for j < k
        side_v = rho_mid * (om[k:k + 1] - om[0:1]) + Interval(-1.0, 1.0) * (rho_half
                                                                         * dw[:k].sum())
        side_p = rho_mid * ((th[k:k + 1] - th[0:1]) * (1.0 / H) - om[0:1] * float(k)) + \
            Interval(-1.0, 1.0) * (rho_half * (w * dw[:k]).sum())
        dvx = _sum(main_x[:k]) + side_v
        dpx = (_sum(main_x[:k] * w) + side_p) * A
        dvy = _sum(ay[:k])
        dpy = _sum(ay[:k] * w) * B
        pad = MODEL_PAD * (k + 1) ** 2 + 1e-12 * (1.0 + k)
        for c, v in enumerate((dpx, dvx, dpy, dvy)):
            cols_lo[k, c], cols_hi[k, c] = float(v.lo[0]) - pad, float(v.hi[0]) + pad
    return StepBounds(cols_lo, cols_hi)


def _sum(x: Interval) -> Interval:
    """An enclosure of the sum of a 1-D interval array (outward rounded)."""
    lo, hi = float(x.lo.sum()), float(x.hi.sum())
    slack = 4 * np.finfo(float).eps * (float(np.abs(x.lo).sum()) + float(np.abs(x.hi).sum()))
    return Interval(np.array([lo - slack]), np.array([hi + slack]))


def _inside(box: Mapping[str, tuple[float, float]],
            bounds: Mapping[str, tuple[float, float]]) -> bool:
    return all(bounds[x][0] <= lo and hi <= bounds[x][1] for x, (lo, hi) in box.items()
               if x in bounds)


class DescentModel(FrameByFrame):
    """The outer loop's system and over-approximation: the boxes of `(px, vx, py, vy, r)` at
    each frame of one step of `inner.period` frames, for controls `(u1 power, rn index)`
    (`frames`). Its end box reaches down to the step's lowest py (the touchdown rule of the
    module docstring); the ceiling is the F_py spec's `hold_within`, held on every frame."""

    state_names = ("px", "vx", "py", "vy", "r")
    control_names = ("u1", "rn")
    periodic = (False,) * 5
    label = "descent-frames"
    sound = True

    def __init__(self, inner: InnerLoop, references: Sequence[str]) -> None:
        self.refs = list(references)
        self.sources = [*self.refs, INIT]
        self.n = inner.period
        m = len(self.sources)
        shape = (m, len(self.refs), len(LANDER_U1), self.n + 1, 4)
        self.lo, self.hi = np.zeros(shape), np.zeros(shape)
        self.allowed = np.zeros((m, len(self.refs)), dtype=bool)
        self.landing = np.zeros((m, len(self.refs)), dtype=bool)
        for (src, dst), step in inner.steps.items():
            i, j = self.sources.index(src), self.refs.index(dst)
            self.allowed[i, j] = True
            self.landing[i, j] = all(_inside(b, LANDING_TARGET) for b in step.boxes)
            for q, p in enumerate(LANDER_U1):
                b = step_bounds(step, p)
                self.lo[i, j, q], self.hi[i, j, q] = b.lo, b.hi
        if not self.allowed.any():
            raise SynthesisError("the inner loop offers no outer step")
        lo = [DESCENT_REGION[x][0] for x in self.state_names[:4]] + [-0.5]
        hi = [DESCENT_REGION[x][1] for x in self.state_names[:4]] + [m - 0.5]
        self.state_bounds = np.array([lo, hi]).T
        self.control_bounds = np.array([[min(LANDER_U1), max(LANDER_U1)],
                                        [0.0, len(self.refs) - 1.0]])

    def _rows(self, x: Interval, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                         np.ndarray]:
        r = np.rint((x.lo[:, 4] + x.hi[:, 4]) / 2).astype(int)
        q = np.searchsorted(np.asarray(LANDER_U1), u[:, 0])
        j = np.rint(u[:, 1]).astype(int)
        ok = (r >= 0) & (r < len(self.sources))
        r = np.where(ok, r, 0)
        return r, q, j, ok & self.allowed[r, j]

    def _frames(self, x: Interval, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per row and frame k = 0..N, the lower and upper ends of (px, vx, py, vy)."""
        r, q, j, _ = self._rows(x, u)
        dlo, dhi = self.lo[r, j, q], self.hi[r, j, q]  # (rows, N+1, 4)
        k = np.arange(self.n + 1, dtype=float)[None, :]
        lo, hi = np.empty_like(dlo), np.empty_like(dhi)
        for c, (vel, gain) in enumerate(((1, A), (None, 0.0), (3, B), (None, 0.0))):
            base_lo = x.lo[:, c][:, None]
            base_hi = x.hi[:, c][:, None]
            if vel is not None:
                base_lo = base_lo + gain * k * x.lo[:, vel][:, None]
                base_hi = base_hi + gain * k * x.hi[:, vel][:, None]
            lo[:, :, c] = base_lo + dlo[:, :, c] - _ROUNDING
            hi[:, :, c] = base_hi + dhi[:, :, c] + _ROUNDING
        return lo, hi

    def frames(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int) -> Iterator[Boxes]:
        """The boxes of frames 1..N of the step; `r` is the next reference `rn` on each (blocked
        where the inner loop has no such switch)."""
        if period != self.n:
            raise SpaceError(f"a descent step is {self.n} frames, not {period}: build the "
                             "descent problem with the inner loop's period")
        x = Interval(lo, hi)
        _, _, j, ok = self._rows(x, u)
        flo, fhi = self._frames(x, u)
        rn = np.where(ok, j, _BLOCK).astype(float)
        for k in range(1, self.n + 1):
            yield np.column_stack([flo[:, k], rn]), np.column_stack([fhi[:, k], rn])

    def bounds_and_hull(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
                        period: int, seed: int) -> Hull:
        """The end box, whose py reaches down to the lowest frame's, and the hull of frames
        1..N-1."""
        end_lo, end_hi, hull_lo, hull_hi = end_and_hull(self.frames(system, lo, hi, u, period))
        end_lo[:, 2] = np.minimum(end_lo[:, 2], hull_lo[:, 2])
        return end_lo, end_hi, hull_lo, hull_hi

    def bounds(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int, seed: int) -> Boxes:
        end_lo, end_hi, _, _ = self.bounds_and_hull(system, lo, hi, u, period, seed)
        return end_lo, end_hi

    def end_box(self, x: Interval, u: np.ndarray) -> Interval:
        """`bounds` as an Interval: the box after the step, py down to its lowest frame."""
        return Interval(*self.bounds(self, x.lo, x.hi, u, self.n, 0))

    def hull_box(self, x: Interval, u: np.ndarray) -> Interval:
        """The touchdown output: the hull over the step's frames 0..N of px, vx and vy (blocked
        where the step's attitude envelope leaves the landing box)."""
        r, _, j, ok = self._rows(x, u)
        lo, hi = self._frames(x, u)
        out_lo, out_hi = lo.min(axis=1), hi.max(axis=1)
        bad = ~(ok & self.landing[r, j])
        out_lo[bad], out_hi[bad] = _BLOCK, _BLOCK
        rn = np.where(ok, j, _BLOCK).astype(float)
        return Interval(np.column_stack([out_lo, rn]), np.column_stack([out_hi, rn]))


class TouchdownHull:
    """The over-approximation of a step that may touch down: `DescentModel.hull_box`, which
    spans the step's frames itself (one step of `period` frames)."""

    label = "touchdown-hull"
    sound = True

    def __init__(self, model: DescentModel) -> None:
        self.model = model

    def bounds(self, system: SystemShape, lo: np.ndarray, hi: np.ndarray, u: np.ndarray,
               period: int, seed: int) -> Boxes:
        if period != self.model.n:
            raise SpaceError(f"a descent step is {self.model.n} frames, not {period}")
        box = self.model.hull_box(Interval(lo, hi), u)
        return box.lo, box.hi


def attitude_problem(mgr: Manager | None = None) -> Problem:
    """The inner loop's problem: `(theta, omega)` on ATTITUDE_REGION at ATTITUDE_BITS, the side
    power `s` in SIDE_POWERS, one frame per step; both components read `(theta, omega, s)`."""
    states = [State(x, *ATTITUDE_REGION[x], bits=ATTITUDE_BITS[x]) for x in ATTITUDE_BITS]
    reads = ("theta", "omega", "s")
    return build_problem(states, [Control("s", SIDE_POWERS)], Safety(dict(ATTITUDE_REGION)),
                         components=[Component(("theta",), reads), Component(("omega",), reads)],
                         name="lander_attitude", mgr=mgr)


def descent_problem(inner: InnerLoop, mgr: Manager | None = None,
                    order: Sequence[str] | None = None,
                    bits: Mapping[str, int] | None = None) -> Problem:
    """The outer loop's problem: `(px, vx, py, vy)` on DESCENT_REGION at DESCENT_BITS (or
    `bits` for some of them) and the
    current reference `r` (its index in the inner loop's references, INIT last), controls `u1`
    (LANDER_U1) and `rn` (the next reference's index); the target is a touchdown inside
    LANDING_TARGET at the level reference, the safe set is `py >= 0`. One step of the problem
    is one outer step (`inner.period` frames, which DescentModel's boxes span)."""
    refs = list(inner.references)
    nbits = max(1, int(np.ceil(np.log2(len(refs) + 1))))
    nb = {**DESCENT_BITS, **(bits or {})}
    states = [State(x, *DESCENT_REGION[x], bits=nb[x]) for x in DESCENT_BITS]
    states.append(State("r", -0.5, 2 ** nbits - 0.5, bits=nbits))
    controls = [Control("u1", LANDER_U1), Control("rn", tuple(float(i) for i in
                                                              range(len(refs))))]
    level = float(refs.index("0")) if "0" in refs else None
    if level is None:
        raise SynthesisError(f"a landing needs the level reference '0' among {refs}")
    target = {x: LANDING_TARGET[x] for x in ("px", "vx")}
    target.update(py=(DESCENT_REGION["py"][0], 0.0), r=(level - 0.5, level + 0.5))
    components = [
        Component(("px",), ("px", "vx", "r", "u1", "rn")),
        Component(("vx",), ("vx", "r", "u1", "rn")),
        Component(("py",), ("py", "vy", "r", "u1", "rn")),
        Component(("vy",), ("vy", "r", "u1", "rn")),
        Component(("r",), ("r", "rn")),
    ]
    problem = build_problem(states, controls, Reach(target=target, safe={
        "py": (0.0, DESCENT_REGION["py"][1])}), components=components, period=inner.period,
        name="lander_descent", mgr=mgr, order=DESCENT_ORDER if order is None else order)
    f_py = problem.specs["F_py"]  # only F_py reads py: the others see it as hidden
    problem.specs["F_py"] = replace(f_py, hold_within={"py": (-np.inf, PY_CEILING)})
    return problem


def touchdown(problem: Problem, end: Mapping[str, Interface], hull: Mapping[str, Interface]
              ) -> dict[str, Interface]:
    """The outer components with the touchdown rule: where the step may touch down
    (`T = E py+. F_py & py+ <= CONTACT_HEIGHT`, cells whose closed box meets it), each
    component of `hull` gives its hull output, elsewhere its end output; such a component then
    reads py and vy too."""
    mgr = problem.mgr
    f_py = end["F_py"]
    low = Interface.box_pred(mgr, f_py.outputs, {"py_next": (DESCENT_REGION["py"][0],
                                                             CONTACT_HEIGHT)},
                             f_py.prec, closed=True)
    touch = mgr.and_exists(f_py.pred, low, f_py.output_bits)
    out = dict(end)
    for name, h in hull.items():
        e = end[name]
        inputs = {**e.inputs, **{x: f_py.inputs[x] for x in ("py", "vy")}}
        prec = {**e.prec, **{x: f_py.prec[x] for x in ("py", "vy")}}
        out[name] = Interface.from_checked(mgr, inputs, e.outputs,
                                           mgr.ite(touch, h.pred, e.pred), prec,
                                           {**e.meta, "touchdown": "hull"})
    return out


def attitude_system() -> Signature:
    """The attitude's state and control names and bounds, for sampling `attitude_box`."""
    return Signature(("theta", "omega"), ("s",),
                     np.array([ATTITUDE_REGION["theta"], ATTITUDE_REGION["omega"]]),
                     np.array([[min(SIDE_POWERS), max(SIDE_POWERS)]]), (False, False))


START_ATTITUDE = {"theta": (-0.1, 0.1), "omega": (-0.1, 0.1)}
"""The attitude box of the environment's resets (`redax/LunarLander-v0`'s default)."""


@dataclass
class LanderCascade:
    """A synthesized cascade: the inner loop, the outer problem, its component interfaces
    (with the touchdown rule), the outer game, and wall and CPU seconds per stage."""

    inner: InnerLoop
    problem: Problem
    components: dict[str, Interface]
    game: GameResult
    seconds: dict[str, float]


def cascade_manager() -> Manager:
    """A manager on the default engine for the cascade, with oxidd's largest apply cache: made
    at the inner loop's first operation, it would be sized for the inner loop's 41 bits, where
    the outer game (58 bits) runs 1.2-1.26x faster with it (255 s against 320 s CPU, 313 s
    against 380 s, side by side). Under a memory cap the cache stays within an eighth of it.
    On another default engine (`REDAX_BDD_ENGINE`, or no oxidd installed), a plain manager."""
    if default_engine() != "oxidd":
        return Manager()
    from redax.core.oxidd_engine import MAX_CACHE_ENTRIES  # imports oxidd itself

    return Manager(cache_entries=MAX_CACHE_ENTRIES)


def synthesize_lander_cascade(*, mgr: Manager | None = None, steps: int | None = None,
                              progress: bool = False, start: Box | None = None,
                              bits: Mapping[str, int] | None = None,
                              callback: Callable[[IterationRecord], None] | None = None
                              ) -> LanderCascade:
    """The inner attitude loop, the outer descent abstraction and its reach-avoid game, in one
    manager (default: `cascade_manager()`); `start` is the attitude box of the
    resets (START_ATTITUDE), `bits` replaces some of DESCENT_BITS, `steps` caps the outer game,
    `callback` sees each outer iteration."""
    mgr = cascade_manager() if mgr is None else mgr
    seconds: dict[str, float] = {}
    clock = _Clock(seconds)
    with clock("inner"):
        att = attitude_problem(mgr)
        comps = abstract_problem(att, attitude_system(), Exhaustive(), SoundBox(attitude_box))
        refs = {name: tube(r) for name, r in REFERENCES.items()}
        inner = inner_loop(att, comps, refs, OUTER_FRAMES, cost=side_cost,
                           initial=dict(start or START_ATTITUDE), slack=SWITCH_SLACK,
                           limits=ATTITUDE_REGION, progress=progress)
    with clock("abstraction"):
        problem = descent_problem(inner, mgr, bits=bits)
        model = DescentModel(inner, list(refs))
        end = abstract_problem(problem, model, Exhaustive(), model)
        hull = {n: abstract(mgr, problem.specs[n], model, Exhaustive(), TouchdownHull(model))
                for n in ("F_px", "F_vx", "F_vy")}
        outer = touchdown(problem, end, hull)
    with clock("synthesis"):
        safe = problem.safe()
        assert safe is not None  # the descent problem gives a safe box
        game = ReachAvoidGame(predecessor(problem, outer), problem.target(),
                              safe).run(steps=steps, progress=progress,
                                                  callback=callback)
    return LanderCascade(inner, problem, outer, game, seconds)


class _Clock:
    """Wall and CPU seconds of named stages, into a dict (`stage`, `stage_cpu`)."""

    def __init__(self, seconds: dict[str, float]) -> None:
        self.seconds = seconds

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        wall, cpu = time.perf_counter(), time.process_time()
        yield
        self.seconds[stage] = time.perf_counter() - wall
        self.seconds[stage + "_cpu"] = time.process_time() - cpu


def flight_action(outer: Mapping[str, float], inner: Mapping[str, float]) -> np.ndarray:
    """The environment action of the outer input `{u1: main power (one of LANDER_U1), rn}`
    and the inner input `{s: side power}`."""
    return powers_to_action(float(outer["u1"]), float(inner["s"]))


def free_flight(observation: np.ndarray, action: np.ndarray) -> np.ndarray:
    """The identified model's next observation (free flight: no ground)."""
    p, s = engine_powers(np.asarray(action, dtype=float).reshape(1, 2))
    return lander_frame(np.asarray(observation, dtype=float).reshape(1, 6), p, s)[0]
