"""Abstraction: sample a black-box system into a finite interface by shared refinement.

A user names the interface (`InterfaceSpec`: inputs and outputs with spaces and bits, which
simulator state or control each one is, the period in simulator steps), picks a sampler
(`redax.abstraction.samplers`) and an over-approximator (`redax.abstraction.overapprox`) and calls
`abstract`.

Sample j is the interface `S_j = I_j & O_j`: `I_j` the input cells of the sample (an
under-approximation of its box), `O_j` the output cells meeting its successor box (an
over-approximation). States that are not inputs of the interface range over their whole domain
and controls that are not inputs over all their given values, so a variable declared irrelevant
is never silently unsound. A successor box leaving a bounded output space makes the sample
empty: its inputs block unless another sample accepts them. For non-empty `O_j`,

    refine_all(S_j) = (OR_j I_j) & AND_j (I_j => O_j),

two balanced trees of BDD operations over memoized interval BDDs; the samples may overlap.
Shared refinability fails exactly where the outputs of overlapping samples do not intersect,
which is how an unsound over-approximation is caught (`NotRefinableError`, or those inputs
block with `check=False`).

The simulator is duck-typed (`System`): redax never imports the environments.

    from redax import Manager, InterfaceSpec, abstract, RandomBoxes, SoundBox
    from redax.models.dubins import DubinsModel, dubins_box, dubins_specs
    mgr = Manager()
    f_x = abstract(mgr, dubins_specs(7)[0], DubinsModel(), RandomBoxes(15000, width=0.04),
                   SoundBox(dubins_box))
    # an interface of a black box: (px, theta, v) -> px_next, omega hidden (all its values)
    spec = InterfaceSpec(inputs={"px": (DynamicCover(-2, 2), 7), "theta": (angle, 7),
                                 "v": EmbeddedGrid(2, .25, .5)},
                         outputs={"px_next": (DynamicCover(-2, 2), 7)},
                         hidden_controls={"omega": (-1.5, 0, 1.5)}, period=1)
    f = abstract(mgr, spec, simulator, ShiftedGrids(), Empirical(k=0, corners=False, axes=2))
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, TypedDict, cast

import numpy as np

from redax.abstraction.merge import merge_table, merge_tree, table_fits
from redax.abstraction.overapprox import FrameApproximator, OverApproximator, SystemShape
from redax.abstraction.parallel import ExecutorChoice, run_tasks
from redax.abstraction.samplers import Axis
from redax.core.bdd import GroupLayout, Manager
from redax.core.interface import NEXT, Interface
from redax.core.spaces import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, Space
from redax.core.types import JSONObject
from redax.errors import (
    NotRefinableError,
    RedaxError,
    SignatureMismatchError,
    SlowStepWarning,
    SpaceError,
    UnknownVariableError,
)
from redax.files.checkpoint import CheckpointLike, SamplingCheckpoint, task_key

VarSpec = Space | tuple[Space, int]
"""A variable of an interface: a space with a fixed precision, or `(space, bits)`."""

class System(SystemShape, Protocol):
    """What `abstract` needs of a simulator (`step` only for simulating over-approximators)."""

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray: ...


class Sampler(Protocol):
    label: str

    def ranges(self, axes: Sequence[Axis]) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class InterfaceSpec:
    """The interface to build from a system.

    inputs / outputs: variable name -> `(space, bits)` (or a space of fixed precision).
        Inputs are states (covers) or controls (`EmbeddedGrid` / `DiscreteSet` points).
    state_map: variable name -> simulator state or control name. By default an input is the
        state or control of its own name and an output `x_next` is state `x`.
    period: simulator steps per interface step (zero-order hold of the controls).
    hidden_states: domain (lo, hi) of the states that are not inputs (default: the simulator's
        `state_bounds`); every sample covers all of it.
    hidden_controls: the values of each control that is not an input; every sample covers all.
    to_controls: maps the control values by name ({name: (N,) array}, inputs and hidden) to
        the simulator's (N, m) controls; by default each name is a simulator control.
    hold_within: simulator state -> closed interval that every frame of a held input
        (frames 1 .. period, the end included) must stay in, checked for the states this
        interface outputs: a sample whose frames may leave it is blocked (a period above 1
        needs an over-approximator with `bounds_and_hull`).
    """

    inputs: Mapping[str, VarSpec]
    outputs: Mapping[str, VarSpec]
    state_map: Mapping[str, str] = field(default_factory=dict)
    period: int = 1
    hidden_states: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    hidden_controls: Mapping[str, Sequence[float]] = field(default_factory=dict)
    to_controls: Callable[[Mapping[str, np.ndarray]], np.ndarray] | None = None
    hold_within: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def axes(self, which: str = "inputs") -> list[Axis]:
        """The variables with their spaces and precisions."""
        out = []
        for name, var in getattr(self, which).items():
            space, bits = var if isinstance(var, tuple) else (var, None)
            out.append(Axis(name, space, space.resolve_bits(bits)))
        return out

    def source(self, name: str) -> str:
        """The simulator state or control that variable `name` is."""
        if name in self.state_map:
            return self.state_map[name]
        if name in self.outputs and name.endswith(NEXT):
            return name[: -len(NEXT)]
        return name


@dataclass
class Samples:
    """Sampled input-output boxes as index ranges at the interface's precision.

    `in_lo, in_hi` (N, n_in): the input cells of each sample; `out_lo, out_hi` (N, n_out): the
    output cells meeting its successor box (cyclic on periodic covers: `hi` may pass the last
    cell and wrap); `ok` (N,): False where the successor box left the output space.
    """

    spec: InterfaceSpec
    in_lo: np.ndarray
    in_hi: np.ndarray
    out_lo: np.ndarray
    out_hi: np.ndarray
    ok: np.ndarray
    meta: JSONObject = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.ok)


# ------------------------------------------------------------------------------ geometry
def _is_points(space: Space) -> bool:
    return isinstance(space, EmbeddedGrid | DiscreteSet)


def cell_box(space: Space, bits: int, lo: np.ndarray, hi: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """The closed box covered by cells `lo..hi` (unwrapped past the end of periodic covers).
    Many boxes over few cells gather their faces from a table of them (the same floats)."""
    m = space.ncells(bits)
    top = 2 * m if getattr(space, "periodic", False) else m  # samplers keep hi < lo + m
    if hasattr(space, "faces") and len(lo) > 4 * top and np.min(lo, initial=0) >= 0:
        faces = space.faces(np.arange(top + 1), m)
        try:  # np.take raises on an index past the table: then face by face
            return np.take(faces, lo), np.take(faces, np.asarray(hi) + 1)
        except IndexError:
            pass
    return space.cell_bounds(lo, bits)[0], space.cell_bounds(hi, bits)[1]


def meeting_ranges(space: Space, bits: int, lo: np.ndarray, hi: np.ndarray,
                   pad: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorized over-approximation: the cells meeting each box `[lo, hi]`, widened by `pad`
    cell widths against rounding. Returns (first, last, ok); `ok` is False where a box is not
    finite or leaves a bounded space. Periodic covers give cyclic ranges with 0 <= first < m."""
    if _is_points(space) or not hasattr(space, "period"):
        raise SpaceError(f"outputs must live on covers of an interval, not {space!r}")
    space = cast("DynamicCover | FixedCover", space)  # a cover of an interval (checked above)
    m = space.ncells(bits)
    scale = m / space.period
    ok = np.isfinite(lo) & np.isfinite(hi) & (lo <= hi)
    if not ok.all():
        lo, hi = np.where(ok, lo, space.lb), np.where(ok, hi, space.lb)
    eps = pad / scale
    if space.periodic:
        a = np.mod(lo - eps - space.lb, space.period) * scale
        first = np.floor(a).astype(np.int64)
        last = np.floor(a + (hi - lo + 2 * eps) * scale).astype(np.int64)
        shift = (first // m) * m
        first, last = first - shift, last - shift
        full = last - first + 1 >= m
        return np.where(full, 0, first), np.where(full, m - 1, last), ok
    ok &= (lo >= space.lb) & (hi <= space.ub)
    a = (np.maximum(lo - eps, space.lb) - space.lb) * scale  # >= 0: truncation is floor
    b = (np.minimum(hi + eps, space.ub) - space.lb) * scale  # below 0 only where clipped to 0
    first = np.minimum(a.astype(np.int64), m - 1)
    last = np.clip(b.astype(np.int64), 0, m - 1)
    return first, last, ok


# ------------------------------------------------------------------------------ sampling
@dataclass(frozen=True)
class SamplingPlan:
    """Where each variable of a spec takes its values from in a system (`_resolve`).

    `in_states`: simulator state column -> input axis; `in_controls`: the input axes of
    control points; `outs`: each output axis with its simulator state column; `hidden`: the
    values of each hidden control; `bounds` (d, 2): the domain every sample covers in each
    state; `controls`: the system's control names, in its column order.
    """

    in_states: dict[int, Axis]
    in_controls: list[Axis]
    outs: list[tuple[Axis, int]]
    hidden: dict[str, Sequence[float]]
    bounds: np.ndarray
    controls: list[str]


@dataclass(frozen=True)
class Signature:
    """The names, bounds and periodicity of a system without a simulator (`System` less
    `step`), for over-approximators that never simulate."""

    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    state_bounds: np.ndarray
    control_bounds: np.ndarray
    periodic: tuple[bool, ...]

    @staticmethod
    def of(spec: InterfaceSpec) -> Signature:
        """The signature a spec implies: its state inputs (covers) in order, then its
        `hidden_states`; its control inputs (points) in order, then its `hidden_controls`."""
        states = [a for a in spec.axes("inputs") if not _is_points(a.space)]
        names = [spec.source(a.name) for a in states]
        covers = [cast("DynamicCover | FixedCover", a.space) for a in states]  # not points
        bounds = [(c.lb, c.ub) for c in covers]
        periodic = [bool(a.space.periodic) for a in states]
        for a in spec.axes("outputs"):
            if spec.source(a.name) not in names and spec.source(a.name) not in spec.hidden_states:
                raise UnknownVariableError(
                    f"output {a.name!r} is state {spec.source(a.name)!r}, which the interface "
                    "neither reads nor bounds in hidden_states: give the system")
        for name, (lo, hi) in spec.hidden_states.items():
            names.append(name)
            bounds.append((lo, hi))
            periodic.append(False)
        controls = [a for a in spec.axes("inputs") if _is_points(a.space)]
        cnames = [spec.source(a.name) for a in controls] + list(spec.hidden_controls)
        grids = [cast("EmbeddedGrid | DiscreteSet", a.space) for a in controls]
        cb = [(float(np.min(g.points)), float(np.max(g.points))) for g in grids]
        cb += [(float(min(v)), float(max(v))) for v in spec.hidden_controls.values() if len(v)]
        return Signature(tuple(names), tuple(cnames), np.array(bounds, dtype=float),
                         np.array(cb, dtype=float).reshape(-1, 2), tuple(periodic))


def _system_of(spec: InterfaceSpec, system: SystemShape | None, overapprox: OverApproximator
               ) -> SystemShape:
    """`system`, or without one the spec's `Signature` (refused for a simulating
    over-approximator)."""
    if system is not None:
        return system
    if getattr(overapprox, "simulates", False):
        raise SpaceError(f"{overapprox!r} simulates the system: give the simulator (system=None "
                         "works only for interval functions and growth bounds)")
    return Signature.of(spec)


def _resolve(spec: InterfaceSpec, system: SystemShape) -> SamplingPlan:
    """Check the spec against the system; where each variable's values come from."""
    states, controls = list(system.state_names), list(system.control_names)
    if int(spec.period) != spec.period or spec.period < 1:
        raise SpaceError(f"the period must be a positive number of steps, got {spec.period}")
    both = set(spec.inputs) & set(spec.outputs)
    if both:
        raise SignatureMismatchError(f"variables {sorted(both)} are both inputs and outputs")
    in_states, in_controls = {}, []
    for a in spec.axes("inputs"):
        src = spec.source(a.name)
        if src in states and not _is_points(a.space):
            in_states[states.index(src)] = a
        elif _is_points(a.space):
            if spec.to_controls is None and src not in controls:
                raise UnknownVariableError(
                    f"input {a.name!r} is a control of points but {src!r} is not a control of "
                    f"the system (controls {controls}); map it or give to_controls")
            in_controls.append(a)
        else:
            raise UnknownVariableError(
                f"input {a.name!r} maps to {src!r}, which is not a state of the system "
                f"(states {states})")
    outs = []
    for a in spec.axes("outputs"):
        src = spec.source(a.name)
        if src not in states:
            raise UnknownVariableError(
                f"output {a.name!r} maps to {src!r}, which is not a state (states {states})")
        outs.append((a, states.index(src)))
    stray = set(spec.state_map) - set(spec.inputs) - set(spec.outputs)
    if stray:
        raise UnknownVariableError(f"state_map names {sorted(stray)}, which are not variables "
                                   f"of the interface")
    return SamplingPlan(in_states, in_controls, outs, _hidden_controls(spec, in_controls, controls),
                        _hidden_bounds(spec, system), controls)


def _hidden_controls(spec: InterfaceSpec, in_controls: list[Axis], controls: list[str]
                     ) -> dict[str, Sequence[float]]:
    """The spec's hidden controls, checked: with the inputs they name every control."""
    hidden = dict(spec.hidden_controls)
    if spec.to_controls is None and set(hidden) - set(controls):
        raise UnknownVariableError(f"hidden controls {sorted(set(hidden) - set(controls))} are "
                                   f"not controls of the system ({controls})")
    if any(len(v) == 0 for v in hidden.values()):
        raise SpaceError("every hidden control needs at least one value")
    named = {spec.source(a.name) if spec.to_controls is None else a.name for a in in_controls}
    if spec.to_controls is None:
        missing = [c for c in controls if c not in named and c not in hidden]
        if missing:
            raise SignatureMismatchError(
                f"controls {missing} are neither inputs nor hidden controls; give their values "
                f"in hidden_controls so that every sample covers them")
    return hidden


def _hidden_bounds(spec: InterfaceSpec, system: SystemShape) -> np.ndarray:
    """The system's state bounds (d, 2), with the spec's hidden states' domains put in."""
    states = list(system.state_names)
    bounds = np.array(system.state_bounds, dtype=float)
    for name, (lo, hi) in spec.hidden_states.items():
        if name not in states:
            raise UnknownVariableError(f"hidden state {name!r} is not a state ({states})")
        if not lo <= hi:
            raise SpaceError(f"hidden state {name!r} has an empty domain [{lo}, {hi}]")
        bounds[states.index(name)] = (lo, hi)
    return bounds


def _control_rows(spec: InterfaceSpec, plan: SamplingPlan, axes: list[Axis], lo: np.ndarray
                  ) -> tuple[np.ndarray, int]:
    """Simulator controls (N * C, m) of every sample and hidden-control combination."""
    n = len(lo)
    combos = list(itertools.product(*plan.hidden.values())) or [()]
    values: dict[str, np.ndarray] = {}
    for a in plan.in_controls:
        v = axes.index(a)
        points = a.space.cell_bounds(lo[:, v], a.bits)[0]
        values[a.name] = np.repeat(points, len(combos))
    for k, name in enumerate(plan.hidden):
        values[name] = np.tile(np.array([c[k] for c in combos], dtype=float), n)
    if spec.to_controls is not None:
        u = np.asarray(spec.to_controls(values), dtype=float).reshape(n * len(combos), -1)
    else:
        u = np.zeros((n * len(combos), len(plan.controls)))
        for a in plan.in_controls:
            u[:, plan.controls.index(spec.source(a.name))] = values[a.name]
        for name in plan.hidden:
            u[:, plan.controls.index(name)] = values[name]
    return u, len(combos)


def _successor_task(shared: tuple[OverApproximator, SystemShape], lo: np.ndarray, hi: np.ndarray,
                    u: np.ndarray, period: int, seed: int, cols: list[int],
                    *hold: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The successor boxes of the output columns `cols`; with `hold` (the (k, 2) boxes that
    columns `cols` must keep in every frame 1..period), NaN where a frame may leave them."""
    overapprox, system = shared
    if hold and period > 1:
        held = cast(FrameApproximator, overapprox)  # `_hold_boxes` checked that it is one
        ylo, yhi, hlo, hhi = (np.asarray(a)[:, cols] for a in
                              held.bounds_and_hull(system, lo, hi, u, period, seed))
        flo, fhi = np.minimum(hlo, ylo), np.maximum(hhi, yhi)
    else:
        ylo, yhi = (np.asarray(a)[:, cols] for a in
                    overapprox.bounds(system, lo, hi, u, period, seed))
        flo, fhi = ylo, yhi
    if hold:
        left = ((flo < hold[0][:, 0]) | (fhi > hold[0][:, 1])).any(axis=1)
        ylo[left], yhi[left] = np.nan, np.nan  # NaN survives the min and max over hidden controls
    return ylo, yhi


def _hold_boxes(spec: InterfaceSpec, plan: SamplingPlan, system: SystemShape,
                overapprox: OverApproximator) -> tuple[np.ndarray, ...]:
    """The `hold_within` interval of each output column as a (k, 2) array (free outputs
    unbounded), or nothing when no frame is held or no output is bounded."""
    names = list(system.state_names)
    stray = set(spec.hold_within) - set(names)
    if stray:
        raise UnknownVariableError(f"hold_within names {sorted(stray)}, which are not states of "
                                   f"the system (states {names})")
    box = np.array([spec.hold_within.get(names[i], (-np.inf, np.inf)) for _, i in plan.outs],
                   dtype=float).reshape(-1, 2)
    if not np.isfinite(box).any():
        return ()
    if not np.all(box[:, 0] <= box[:, 1]):
        raise SpaceError(f"hold_within has an empty interval: {dict(spec.hold_within)}")
    for (_, i), (blo, bhi) in zip(plan.outs, box, strict=True):
        if system.periodic[i] and np.isfinite([blo, bhi]).any():
            raise SpaceError(f"hold_within bounds {names[i]!r}, a periodic state: a circle has "
                             "no interval to stay in")
    if spec.period > 1 and not hasattr(overapprox, "bounds_and_hull"):
        raise SpaceError(f"{overapprox!r} gives no hull of the intermediate frames, which "
                         f"hold_within needs (SoundBox, Enclosure, GrowthBound and Empirical do)")
    return (box,)


class SampleOptions(TypedDict, total=False):
    """The keyword options of `sample` (for functions that pass them on)."""

    executor: ExecutorChoice
    chunk_size: int | None
    seed: int
    progress: bool
    checkpoint: CheckpointLike | SamplingCheckpoint | None


def sample(spec: InterfaceSpec, system: SystemShape | None, sampler: Sampler,
           overapprox: OverApproximator, *, executor: ExecutorChoice = "auto",
           chunk_size: int | None = None, seed: int = 0, progress: bool = False,
           checkpoint: CheckpointLike | SamplingCheckpoint | None = None) -> Samples:
    """Draw the samples of `spec` and over-approximate their successors (no BDD work).

    `system` may be None when `overapprox` never simulates (`SoundBox`, `GrowthBound`): the
    states are then those of `Signature.of(spec)`, in its order.

    Chunks of about `chunk_size` simulated boxes (whole samples, each simulated once per
    combination of the hidden controls it covers) go to the executor, so a spec with hidden
    controls is not split into a few large, unbalanced tasks; chunk c draws its random numbers from
    `SeedSequence([seed, c])`, so the result does not depend on the executor. The default is
    4096 boxes, or, for an over-approximator that draws no random numbers (`chunk_rows`: the
    growth bound, box functions) sampled in this process, `chunk_rows(d, m)` boxes (by memory,
    `redax.abstraction.overapprox.chunk_rows_for`), whose results do not depend on the chunks.
    Each chunk's successor boxes become cell ranges as soon as the chunk is done, so no chunk's
    boxes wait for the others. `checkpoint` (a path, `redax.files.checkpoint.Checkpoint` or
    `SamplingCheckpoint`) keeps finished chunks on disk: a rerun with the same file only samples
    the chunks it lacks, and gives the same samples.
    """
    system = _system_of(spec, system, overapprox)
    plan = _resolve(spec, system)
    axes = spec.axes("inputs")
    in_lo, in_hi = sampler.ranges(axes)
    n, d = len(in_lo), len(system.state_names)
    lo = np.repeat(plan.bounds[None, :, 0], n, axis=0)
    hi = np.repeat(plan.bounds[None, :, 1], n, axis=0)
    for i, a in plan.in_states.items():
        v = axes.index(a)
        lo[:, i], hi[:, i] = cell_box(a.space, a.bits, in_lo[:, v], in_hi[:, v])
    u, ncombo = _control_rows(spec, plan, axes, in_lo)
    if ncombo > 1:
        lo, hi = np.repeat(lo, ncombo, axis=0), np.repeat(hi, ncombo, axis=0)
    cols = [i for _, i in plan.outs]
    per_box = overapprox.points_per_box(d) if hasattr(overapprox, "points_per_box") else 1
    points = len(lo) * per_box
    large = hasattr(overapprox, "points_per_box") and points >= 200_000
    if chunk_size is None:
        here = executor == "serial" or (executor in ("auto", None) and not large)
        chunk_size = overapprox.chunk_rows(d, u.shape[1]) \
            if here and hasattr(overapprox, "chunk_rows") else 4096
    rows = max(1, chunk_size // ncombo) * ncombo
    hold = _hold_boxes(spec, plan, system, overapprox)
    tasks = [(lo[s:s + rows], hi[s:s + rows], u[s:s + rows], spec.period,
              int(np.random.SeedSequence([seed, c]).generate_state(1)[0]), cols, *hold)
             for c, s in enumerate(range(0, len(lo), rows))]
    k = len(cols)
    out_lo = np.empty((n, k), np.int64)
    out_hi = np.empty((n, k), np.int64)
    ok = np.ones(n, dtype=bool)
    moves: dict[str, float] = {}
    held_blocked = 0
    per = rows // ncombo

    def absorb(c: int, result: tuple[np.ndarray, ...]) -> None:
        """Task c's successor boxes (of samples `c * per ..`) as cell ranges."""
        nonlocal held_blocked
        ylo, yhi = result
        want = min(per, n - c * per) * ncombo
        if len(ylo) != want or len(yhi) != want:
            raise RedaxError(f"sampling task {c} returned {len(ylo)} successor boxes for "
                             f"{want} simulated boxes")
        if ncombo > 1:  # cover every hidden-control combination
            ylo = ylo.reshape(len(ylo) // ncombo, ncombo, k).min(axis=1)
            yhi = yhi.reshape(len(yhi) // ncombo, ncombo, k).max(axis=1)
        at = slice(c * per, c * per + len(ylo))
        for w, (a, _) in enumerate(plan.outs):
            out_lo[at, w], out_hi[at, w], okw = meeting_ranges(a.space, a.bits, ylo[:, w],
                                                               yhi[:, w])
            ok[at] &= okw
        for name, move in _moves(plan, axes, in_lo[at], in_hi[at], ylo, yhi, ok[at]).items():
            moves[name] = max(move, moves.get(name, 0.0))
        if hold:
            held_blocked += int(np.isnan(ylo).any(axis=1).sum())

    _run_checkpointed(tasks, (overapprox, system), executor, large, progress, checkpoint, absorb)
    meta: JSONObject = {"sampler": repr(sampler), "overapprox": overapprox.label,
            "overapprox_repr": repr(overapprox), "sound": bool(overapprox.sound),
            "samples": int(n), "simulated_boxes": int(len(lo)), "simulated_points": int(points),
            "blocked_samples": int(n - ok.sum()), "period": int(spec.period)}
    _warn_slow_steps(plan, moves, meta)
    if hold:
        meta["hold_within"] = {k: list(map(float, v)) for k, v in spec.hold_within.items()}
        meta["held_frame_blocked"] = held_blocked
    return Samples(spec, in_lo, in_hi, out_lo, out_hi, ok, meta)


def _moves(plan: SamplingPlan, axes: list[Axis], in_lo: np.ndarray, in_hi: np.ndarray,
           ylo: np.ndarray, yhi: np.ndarray, ok: np.ndarray) -> dict[str, float]:
    """For each output whose state is also an input: the largest move, in cells of the
    output, of a successor box's centre from its sample's centre, over the samples `ok`."""
    moves = {}
    for w, (a, i) in enumerate(plan.outs):
        src = plan.in_states.get(i)
        if src is None or a.space.periodic or not ok.any():
            continue
        v = axes.index(src)
        cell_lo, cell_hi = cell_box(src.space, src.bits, in_lo[ok, v], in_hi[ok, v])
        centre = 0.5 * (cell_lo + cell_hi)
        moves[a.name] = float(np.abs(0.5 * (ylo[ok, w] + yhi[ok, w]) - centre).max()
                              / _first_width(a))
    return moves


def _first_width(a: Axis) -> float:
    """The width of the first cell of output axis `a`."""
    lo, hi = a.space.cell_bounds(np.zeros(1, dtype=np.int64), a.bits)
    return float(hi[0] - lo[0])


def _warn_slow_steps(plan: SamplingPlan, moves: dict[str, float], meta: dict) -> None:
    """Keep the largest moves (`_moves`) in `meta["cells_per_step"]`; below one cell a
    `SlowStepWarning`: the successors of a cell meet its neighbours though no state can leave
    it in one step, so the abstraction drifts faster than the system."""
    axes = {a.name: a for a, _ in plan.outs}
    for name, move in moves.items():
        if move < 1:
            width = _first_width(axes[name])
            warnings.warn(f"{name}: in one step ({meta['period']} simulator steps) a successor "
                          f"moves at most {move:.2g} of a cell {width:.3g} wide, "
                          "yet the abstraction lets it drift a whole cell a step; hold inputs "
                          "for more steps or take coarser cells of this state", SlowStepWarning,
                          stacklevel=3)
    if moves:
        meta["cells_per_step"] = moves


def _run_checkpointed(tasks: list[tuple], shared: tuple, executor: ExecutorChoice, large: bool,
                      progress: bool, checkpoint: CheckpointLike | SamplingCheckpoint | None,
                      absorb: Callable[[int, tuple[np.ndarray, ...]], None]) -> None:
    """`run_tasks` of the successor tasks, each result handed to `absorb(i, result)` as it
    arrives, skipping (and recording) those in `checkpoint`."""
    if checkpoint is None:
        run_tasks(_successor_task, tasks, shared, executor, large=large, progress=progress,
                  on_result=absorb, keep_results=False)
        return
    store = checkpoint if isinstance(checkpoint, SamplingCheckpoint) else \
        SamplingCheckpoint(checkpoint)
    keys = [task_key(t, repr(shared[0])) for t in tasks]
    todo = []
    for i, k in enumerate(keys):  # the finished tasks now, the others as they finish
        if k in store:
            absorb(i, store.get(k))
        else:
            todo.append(i)

    def done(j: int, result: tuple[np.ndarray, ...]) -> None:
        store.add(keys[todo[j]], result)
        absorb(todo[j], result)

    try:
        run_tasks(_successor_task, [tasks[i] for i in todo], shared, executor, large=large,
                  progress=progress, on_result=done, keep_results=False)
    except BaseException:
        store.flush()
        raise
    if store.checkpoint.final:
        store.flush()


# ------------------------------------------------------------------------------ BDD building
def declare_by_sharing(mgr: Manager, specs: Sequence[InterfaceSpec],
                       order: Sequence[str] | None = None) -> list[str]:
    """Register and declare every variable of `specs`: the default variable order.

    Variables that are the same state or control (`InterfaceSpec.source`: `x`, its aliases
    and its next-state copy `x_next`) form a group whose bits are interleaved, most significant
    first (x_0, x_next_0, x_1, ...), the order relational products want. Groups read by more
    components go on top: a variable read by many components (the Dubins heading, the lander's
    side engine) couples them, and on top it keeps the intermediate sinks of the decomposed
    predecessor small (13x faster on the Dubins reach game than heading-last). Groups read
    equally often and produced by components that do not read each other's go in the order
    `DecompCPre` replaces their next states by default (py above px on Dubins, 12-15% faster
    there); the rest keep the order they were first read in (coupled components, like the
    lander's attitude, ran 2x the nodes the other way). `order` (group names, i.e. sources) puts
    those groups first, in that order. Groups already declared keep their bits. Returns the
    order of the groups."""
    spaces: dict[str, tuple[Space, int]] = {}
    groups: dict[str, list[str]] = {}
    reads: dict[str, int] = {}
    for spec in specs:
        for which in ("inputs", "outputs"):
            for a in spec.axes(which):
                spaces[a.name] = (a.space, max(a.bits, spaces.get(a.name, (a.space, 0))[1]))
                members = groups.setdefault(spec.source(a.name), [])
                if a.name not in members:
                    members.append(a.name)
        for a in spec.axes("inputs"):
            reads[spec.source(a.name)] = reads.get(spec.source(a.name), 0) + 1
        for h in spec.hidden_controls:
            reads[h] = reads.get(h, 0) + 1
    outputs = {o for spec in specs for o in spec.outputs}
    producer = {spec.source(o): k for k, spec in enumerate(specs) for o in spec.outputs}
    read_by = [{spec.source(a.name) for a in spec.axes("inputs")} | set(spec.hidden_controls)
               for spec in specs]
    names = _ties_as_eliminated(sorted(groups, key=lambda n: -reads.get(n, 0)), reads, producer,
                                read_by)
    if order is not None:
        names = [n for n in order if n in groups] + [n for n in names if n not in order]
    fresh = []
    for n in names:
        group = sorted(groups[n], key=lambda v: v in outputs)  # inputs first
        for g in group:
            mgr.register(g, spaces[g][0])
        if all(mgr.declared_bits(g) == 0 for g in group):
            mgr.declare(*group, bits=max(spaces[g][1] for g in group))
            fresh.append(n)
    _record_layout(mgr, {n: sorted(groups[n], key=lambda v: v in outputs)
                         for n in groups if n in fresh},
                   {n for n in fresh if n not in producer}, reads, order is not None)
    return names


def _ties_as_eliminated(names: list[str], reads: dict[str, int], producer: dict[str, int],
                        read_by: list[set[str]]) -> list[str]:
    """`names`, sorted by reads, where the groups read equally often are produced by different
    components, none of which reads another of those groups (`producer`: group -> index of its
    component; `read_by[k]`: the groups component k reads): those go in the order `DecompCPre`
    eliminates such components by default, more readers besides the producer first, then the
    later component. Groups of coupled components, and all others, keep their places."""
    out = list(names)
    for r in {reads.get(n, 0) for n in names}:
        slots = [k for k, n in enumerate(out) if reads.get(n, 0) == r and n in producer]
        tied = [out[k] for k in slots]
        if len({producer[n] for n in tied}) < len(tied) or any(
                m != n and m in read_by[producer[n]] for n in tied for m in tied):
            continue
        # of equal reads, a group its producer does not read has one more other reader
        tied.sort(key=lambda n: (n in read_by[producer[n]], -producer[n]))
        for k, n in zip(slots, tied, strict=True):
            out[k] = n
    return out


def _record_layout(mgr: Manager, groups: dict[str, list[str]], controls: set[str],
                   reads: dict[str, int], explicit: bool) -> None:
    """Add the newly declared `groups` to `mgr.layout` (see `redax.core.bdd.GroupLayout`)."""
    if not groups:
        return
    if mgr.layout is None:
        mgr.layout = GroupLayout({}, set(), {}, explicit)
    mgr.layout.groups.update(groups)
    mgr.layout.controls |= controls
    mgr.layout.reads.update({n: reads.get(n, 0) for n in groups})
    mgr.layout.explicit = mgr.layout.explicit or explicit


def build(mgr: Manager, samples: Samples, *, check: bool = True, method: str = "auto"
          ) -> Interface:
    """The shared refinement of the samples as an interface (see the module docstring).

    `method`: "table" (numpy over the fine input cells, then one BDD), "tree" (balanced trees
    of BDD operations), or "auto" (the table where the input grid is small enough).
    """
    spec = samples.spec
    declare_by_sharing(mgr, [spec])
    ins, outs = spec.axes("inputs"), spec.axes("outputs")
    arrays = (samples.in_lo, samples.in_hi, samples.out_lo, samples.out_hi)
    if np.all(samples.ok):
        parts: tuple[np.ndarray, ...] = arrays
    else:  # the rows of the samples with a successor box (take: 5x boolean indexing)
        keep = np.flatnonzero(samples.ok)
        lo = np.take(samples.in_lo, keep, axis=0)
        hi = lo if samples.in_hi is samples.in_lo else np.take(samples.in_hi, keep, axis=0)
        parts = (lo, hi, *(np.take(a, keep, axis=0) for a in arrays[2:]))  # one array stays one
    if method == "auto":
        method = "table" if table_fits(ins, outs, parts[2], parts[3]) else "tree"
    if method == "table":
        if not table_fits(ins, outs, parts[2], parts[3]):
            raise SpaceError("the table method needs at most 24 input bits and periodic output "
                             "ranges shorter than half a turn; use method='tree'")
        pred, conflict = merge_table(mgr, ins, outs, *parts)
    elif method == "tree":
        pred, conflict = merge_tree(mgr, ins, outs, *parts)
    else:
        raise SpaceError(f"unknown merge method {method!r}: use 'auto', 'table' or 'tree'")
    bits = {a.name: a.bits for a in (*ins, *outs)}
    # the signature and precisions are checked on `true`: the merge reads only the bits of ins
    # and outs at these precisions, so pred's support is not walked (a Python walk on oxidd)
    sig = Interface(mgr, {a.name: a.space for a in ins}, {a.name: a.space for a in outs},
                    None, bits)
    iface = Interface.from_checked(mgr, sig.inputs, sig.outputs, pred & sig.valid(), sig.prec,
                                   meta={**samples.meta, "merge": method})
    iface.meta["transitions"] = mgr.count(iface.pred, len(iface.bits_of(iface.vars)))
    if conflict:
        if check:
            raise NotRefinableError(
                f"samples of {sorted(spec.outputs)} are not shared refinable: overlapping input "
                f"boxes have disjoint successor boxes (the over-approximation "
                f"{samples.meta.get('overapprox')} is not sound there); check=False makes "
                f"those inputs block")
        iface.meta["conflicting_inputs"] = True
    return iface


def abstract(mgr: Manager, spec: InterfaceSpec, system: SystemShape | None, sampler: Sampler,
             overapprox: OverApproximator, *, executor: ExecutorChoice = "auto",
             chunk_size: int | None = None, seed: int = 0, check: bool = True,
             method: str = "auto", progress: bool = False,
             checkpoint: CheckpointLike | SamplingCheckpoint | None = None) -> Interface:
    """Sample `system` as `spec` says and merge the samples by shared refinement.

    `meta` of the result records the sampler, the over-approximator, whether it is `sound`, the
    sample counts and the transitions (pairs of an input cell and an output cell). Refining the
    result with more samples (`|`) only moves it up the refinement order (anytime).
    `checkpoint`, `system=None`: see `sample`.
    """
    s = sample(spec, system, sampler, overapprox, executor=executor, chunk_size=chunk_size,
               seed=seed, progress=progress, checkpoint=checkpoint)
    return build(mgr, s, check=check, method=method)

