"""SCOTS v0.2's boost DC-DC converter (`examples/dcdc`) as a redax abstraction (pure math).

The state is `x = (i_l, v_c)`, the inductor current and the capacitor voltage; the switch
`u in {1, 2}` selects one of two affine modes, `x' = A_u x + b` with `b = (v_s / x_l, 0)` and

    A_1 = [[-r_l / x_l,  0                      ],
           [ 0,         -1 / (x_c (r_0 + r_c))  ]],
    A_2 = [[-(r_l + r_0 r_c / (r_0 + r_c)) / x_l,  -r_0 / (5 x_l (r_0 + r_c))],
           [ 5 r_0 / (x_c (r_0 + r_c)),            -1 / (x_c (r_0 + r_c))    ]],

with x_c = 70, x_l = 3, r_c = 0.005, r_l = 0.05, r_0 = 1, v_s = 1. The system is sampled every
tau = 0.5; the centre of a cell follows RK4 (5 steps per tau, as SCOTS integrates it) and its
radius the growth bound `r' = L_u r`, where `L_u` is `A_u` with its off-diagonal entries taken
in absolute value (`L_ii = df_i/dx_i`, `L_ij = |df_i/dx_j|`: exact bounds for an affine field),
so `r(tau) = exp(L_u tau) r(0)`.

The grid is SCOTS's: spacing eta = 2 / 4000 on `[1.15, 1.55] x [5.45, 5.85]`, rounded as SCOTS
rounds it (`redax.abstraction.grids.grid_cover`: 800 x 799 cells, centres 1.1505 .. 1.55 and
5.4505 .. 5.8495), and the two modes make 1,278,400 (cell, mode) samples. The objective is
safety in the cells whose closed box lies inside `[1.15, 1.55] x [5.45, 5.85]` (SCOTS's
`safeset`, which drops the last column of i_l cells, centred on 1.55).

`dcdc_specs` declares the one interface `F: (i_l, v_c, u) -> (i_l_next, v_c_next)` on a manager,
`dcdc_growth_bound` is its over-approximator, and `run_dcdc` abstracts it and solves the safety
game, timing each stage. It wins 593,089 cells in 58 steps, SCOTS's own result: the controller
this gives, written in SCOTS's `controller.scs` format (a line per winning cell, its valid
inputs), has exactly the length of the file SCOTS v0.2 writes for this example, and the same
lines where compared.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Unpack

import numpy as np

from redax.abstraction.build import (
    InterfaceSpec,
    SampleOptions,
    Sampler,
    build,
    declare_by_sharing,
    sample,
)
from redax.abstraction.grids import grid_cover
from redax.abstraction.overapprox import GrowthBound
from redax.abstraction.samplers import Exhaustive
from redax.core.bdd import Manager
from redax.core.interface import Interface
from redax.core.spaces import EmbeddedGrid, FixedCover
from redax.core.timing import timed
from redax.files.json_fields import json_int
from redax.synthesis.games import GameResult, SafetyGame
from redax.synthesis.predecessors import ControlPre

DCDC_XC, DCDC_XL, DCDC_RC, DCDC_RL, DCDC_R0, DCDC_VS = 70.0, 3.0, 0.005, 0.05, 1.0, 1.0
DCDC_TAU = 0.5
DCDC_SUBSTEPS = 5
DCDC_ETA = 2.0 / 4e3
DCDC_LB = (1.15, 5.45)
DCDC_UB = (1.55, 5.85)
DCDC_MODES = (1.0, 2.0)
DCDC_STATES = ("i_l", "v_c")


def dcdc_matrices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`(A, L, b)`: the modes' matrices `A` (2, 2, 2) (mode 1 first), their growth matrices
    `L` (`A` with off-diagonal entries in absolute value) and the offset `b` (2,)."""
    xc, xl, rc, rl, r0, vs = DCDC_XC, DCDC_XL, DCDC_RC, DCDC_RL, DCDC_R0, DCDC_VS
    a1 = [[-rl / xl, 0.0], [0.0, -1.0 / (xc * (r0 + rc))]]
    a2 = [[-(1.0 / xl) * (rl + r0 * rc / (r0 + rc)), -(1.0 / xl) * r0 / (5.0 * (r0 + rc))],
          [(1.0 / xc) * 5.0 * r0 / (r0 + rc), -(1.0 / xc) * (1.0 / (r0 + rc))]]
    a = np.array([a1, a2])
    growth = a.copy()
    off = ~np.eye(2, dtype=bool)
    growth[:, off] = np.abs(growth[:, off])
    return a, growth, np.array([vs / xl, 0.0])


_A, _L, _B = dcdc_matrices()


def dcdc_rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """`A_u x + b` for (N, 2) states and (N, 1) switch positions in {1, 2}."""
    two = u[:, 0] > 1.5
    i, v = x[:, 0], x[:, 1]
    (a, _), (_, d) = _A[0]
    (p, q), (r, s) = _A[1]
    di = np.where(two, p * i + q * v, a * i) + _B[0]
    dv = np.where(two, r * i + s * v, d * v)
    return np.stack([di, dv], axis=1)


def dcdc_growth(u: np.ndarray) -> np.ndarray:
    """The growth matrices `L_u` (N, 2, 2) of (N, 1) switch positions."""
    return np.take(_L, (np.asarray(u)[:, 0] > 1.5).astype(np.intp), axis=0)


def dcdc_growth_bound(substeps: int = DCDC_SUBSTEPS) -> GrowthBound:
    """The growth-bound over-approximation of one sampling period tau (sound: `L_u` bounds the
    Jacobian of the affine field exactly, up to the RK4 error of the centre)."""
    return GrowthBound(dcdc_rhs, dcdc_growth, DCDC_TAU, substeps)


def dcdc_covers(eta: float = DCDC_ETA, lb: Sequence[float] = DCDC_LB,
                ub: Sequence[float] = DCDC_UB) -> dict[str, FixedCover]:
    """The SCOTS grid of each state (cells centred on the multiples of `eta` SCOTS keeps)."""
    return {x: grid_cover(lo, hi, eta, name=x, strict=False)
            for x, lo, hi in zip(DCDC_STATES, lb, ub, strict=True)}


def dcdc_specs(mgr: Manager, order: Sequence[str] | None = None, *, eta: float = DCDC_ETA,
               lb: Sequence[float] = DCDC_LB, ub: Sequence[float] = DCDC_UB
               ) -> list[InterfaceSpec]:
    """The interface `F: (i_l, v_c, u) -> (i_l_next, v_c_next)` on the SCOTS grid of spacing
    `eta` over `[lb, ub]` (the switch an `EmbeddedGrid` of {1, 2}), its variables declared on
    `mgr` by `declare_by_sharing` (`order`: the groups `i_l`, `v_c`, `u` to put on top, in that
    order). Returns `[F]`."""
    covers = dcdc_covers(eta, lb, ub)
    states = {x: (c, c.num_bits) for x, c in covers.items()}
    spec = InterfaceSpec(inputs={**states, "u": EmbeddedGrid(2, *DCDC_MODES)},
                         outputs={x + "_next": v for x, v in states.items()})
    declare_by_sharing(mgr, [spec], order)
    return [spec]


def dcdc_safe(mgr: Manager, spec: InterfaceSpec, lb: Sequence[float] = DCDC_LB,
              ub: Sequence[float] = DCDC_UB) -> Interface:
    """The safe set: the cells whose closed box lies inside `[lb, ub]`."""
    axes = {a.name: a for a in spec.axes("inputs")}
    spaces = {x: axes[x].space for x in DCDC_STATES}
    bits = {x: axes[x].bits for x in DCDC_STATES}
    box = {x: (lo, hi) for x, lo, hi in zip(DCDC_STATES, lb, ub, strict=True)}
    return Interface.box_sink(mgr, spaces, box, bits, inner=True, clip=True)


@dataclass
class DcdcRun:
    """What `run_dcdc` returns: the abstraction, the safety game's result, the number of
    winning cells, the game's steps, the abstraction's transitions and blocked samples, and
    wall and CPU seconds per stage (`sampling`, `merge`, `synthesis`; `abstraction` is the
    first two; CPU seconds are keyed `<stage>_cpu`)."""

    interface: Interface
    game: GameResult
    winning: int
    steps: int
    transitions: int
    blocked: int
    seconds: dict[str, float] = field(default_factory=dict)


def run_dcdc(mgr: Manager | None = None, *, eta: float = DCDC_ETA,
             order: Sequence[str] | None = None, sampler: Sampler | None = None,
             substeps: int = DCDC_SUBSTEPS, **sampling: Unpack[SampleOptions]) -> DcdcRun:
    """Abstract the converter on the grid of spacing `eta` (every cell and mode by default,
    `sampler` otherwise) and solve the safety game of staying in the cells inside the box.
    `sampling`: more options of `redax.abstraction.build.sample` (e.g. `executor`, `chunk_size`)."""
    mgr = Manager() if mgr is None else mgr
    spec = dcdc_specs(mgr, order, eta=eta)[0]
    seconds: dict[str, float] = {}
    samples = timed(seconds, "sampling", lambda: sample(
        spec, None, sampler or Exhaustive(), dcdc_growth_bound(substeps), **sampling))
    f = timed(seconds, "merge", lambda: build(mgr, samples))
    seconds["abstraction"] = seconds["sampling"] + seconds["merge"]
    seconds["abstraction_cpu"] = seconds["sampling_cpu"] + seconds["merge_cpu"]
    states = [(x, x + "_next") for x in DCDC_STATES]
    game = timed(seconds, "synthesis", lambda: SafetyGame(
        ControlPre(f, states, ["u"]), dcdc_safe(mgr, spec)).run(progress=False))
    return DcdcRun(f, game, game.winning.count(), game.steps,
                   json_int(f.meta["transitions"], "transitions"),
                   json_int(samples.meta["blocked_samples"], "blocked_samples"), seconds)
