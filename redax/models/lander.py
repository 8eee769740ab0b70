"""The paper's lunar lander (appendix "Lunar Lander") as a synthesis problem: landing on the pad.

State `(px, py, vx, vy, theta, omega)` in the environment's normalized units, controls `u1`
(main engine power, one of LANDER_U1) and `u2` (side engine power in LANDER_U2), and six
interfaces with heterogeneous bits, held for `period` frames:

    F_px: (px, vx, theta, u) -> px+      F_vx: (vx, theta, omega, u) -> vx+
    F_py: (py, vy, u) -> py+             F_vy: (vy, u) -> vy+
    F_theta: (theta, omega, u2) -> theta+   F_omega: (omega, u2) -> omega+

The vertical interfaces read no angle: theta ranges over its domain, where cos(theta) >= 0.92.

The objective is a landing. The abstraction is free flight, so its height `py` extends below the
ground (`py < 0`, where the feet touch it): a step that ends there touched down during the step.
The target is touchdown in the pad's middle (`|px| <= .11`, the feet 0.067 further out, the pad
0.2), nearly upright and slow (`|vx| <= .125`, `|theta|, |omega| <= .25`); the domain bounds the
descent speed (`vy >= -.44`), so every touchdown is below the environment's crash speed of 0.5
(`hypot(.125, .44) = .46`). A faster sideways touchdown turns into a spin on impact that the
environment counts as leaving its region, and a tighter attitude box leaves no horizontal
state that can wait in it. From
every such state just above the ground, the environment lands (both legs on the pad, at rest)
with the engines off. Below-ground states outside the target are crashes: the game avoids them
(its safe set is `py >= 0` and the target).

Nothing here imports the environment: the map from engine powers to actions is passed in.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redax.abstraction.overapprox import Empirical, SoundBox
from redax.core.bdd import Manager
from redax.errors import ControllerError, SynthesisError
from redax.models.lander_model import LanderModel, lander_box
from redax.pipeline.problem import Problem
from redax.pipeline.system import Component, Control, Reach, State, build_problem

LANDER_U1 = (0.0, 0.66, 0.83, 1.0)
LANDER_U2 = (-0.5, 0.0, 0.5)
STATES = ("px", "py", "vx", "vy", "theta", "omega")
# Dyadic bounds: every cell face of these grids is a float exactly, so the ground (py = 0) and
# the target's edges are faces and no row of cells is lost to rounding at an edge.
LANDING_REGION = {"px": (-0.5, 0.5), "py": (-0.1875, 1.3125), "vx": (-0.5, 0.5),
                  "vy": (-0.4375, 0.5625), "theta": (-0.5, 0.5), "omega": (-0.5, 0.5)}
LANDING_TARGET = {"py": (-0.1875, 0.0), "px": (-0.109375, 0.109375), "vx": (-0.125, 0.125),
                  "theta": (-0.25, 0.25), "omega": (-0.25, 0.25)}
IDLE = {"u1": 0.0, "u2": 0.0}
"""Engines off: the controls a policy falls back to outside its winning set."""
LANDER_ORDER = ("theta", "omega", "u2", "u1", "vx", "vy", "py", "px")
"""The variable order of `lander_problem`: the attitude and the controls on top (every component
reads them), then the velocities, the positions at the bottom. The fastest of 31 orders on the
`tiny` preset (`scripts/bench_orders.py`, 5.95 s CPU against 8.72 s for the order before it,
the horizontal chain on top), and on `small` 8.1 s against 11.4 s."""


@dataclass(frozen=True)
class LanderPreset:
    """A grid for the landing problem: bits per state, the bits of theta where px and py read it,
    the period in frames, the node budget above which the game coarsens (None: exact), the
    default game-step cap, the environment options it is for, and what it is for."""

    bits: Mapping[str, int]
    theta_pos: int = 3
    period: int = 9
    max_nodes: int | None = None
    steps: int | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    purpose: str = ""


_GRID = {"px": 6, "py": 6, "vx": 6, "vy": 5, "theta": 4, "omega": 5}

LANDER_PRESETS: dict[str, LanderPreset] = {
    # 2^32 cells: 10 steps to a fixed point (about 11 s of synthesis on 2 cores); the basin
    # reaches py ~0.25 when descending and ~0.1 at rest, so this preset's environment starts
    # hovering just above the pad.
    "tiny": LanderPreset(
        _GRID, env_kwargs={"initial_state": [[-0.05, 0.05], [0.03, 0.06], [-0.02, 0.02],
                                             [-0.02, 0.02], [-0.02, 0.02], [-0.02, 0.02]]},
        purpose="lands from a hover just above the pad (py .03-.06; CI-sized)"),
    # The same grid for the environment's default start box (py .9-1.2), which its basin does
    # not reach: the horizontal chain cannot be held inside the touchdown box for longer than
    # about six steps at this precision, and the finer grids that can hold it (theta 5 bits,
    # omega 6 bits) blow the basins' BDDs up past 10^6 nodes within four steps.
    "small": LanderPreset(
        _GRID, purpose="aims at the environment's default start box (py .9-1.2), which its "
                       "basin does not reach yet"),
    "paper": LanderPreset(
        {"px": 8, "py": 8, "vx": 6, "vy": 6, "theta": 5, "omega": 4}, max_nodes=1_000_000,
        steps=25, purpose="the paper's table of bits (256x256x64x64x32x16), coarsened above "
                          "10^5-10^6 nodes, capped at 25 steps"),
}


PowersToAction = Callable[[np.ndarray | float, np.ndarray | float], np.ndarray]
"""The paper's engine powers (main, side; arrays or numbers) -> environment actions."""


def lander_problem(to_action: PowersToAction,
                   preset: str = "small", period: int | None = None,
                   target: Mapping[str, tuple[float, float]] | None = None,
                   mgr: Manager | None = None,
                   region: Mapping[str, tuple[float, float]] | None = None,
                   bits: Mapping[str, int] | None = None,
                   order: Sequence[str] | None = None) -> Problem:
    """The landing problem on a preset's grid (see the module), `period` frames per step
    (default: the preset's); `region` replaces some bounds of LANDING_REGION and `bits` some
    of the preset's bits (states outside `region` are lost); `order`: the variable order
    (groups, top first; default: LANDER_ORDER).

    `to_action(u1, u2)` maps the paper's engine powers to environment actions (pass
    `envs.paper_to_action`). Controls: `u1` is a main engine power of LANDER_U1 (on a
    `DiscreteSet(4)` of its indices that carries the powers, so the controller hands back the
    power), `u2` is a point of `EmbeddedGrid(3, -.5, .5)`. `target` replaces LANDING_TARGET.
    """
    if preset not in LANDER_PRESETS:
        raise SynthesisError(f"unknown lander preset {preset!r}; use one of {list(LANDER_PRESETS)}")
    pre = LANDER_PRESETS[preset]
    period = pre.period if period is None else period
    if isinstance(period, bool) or not isinstance(period, int) or period < 1:
        raise SynthesisError(f"period must be a positive number of frames, got {period!r}")
    if set(bits or {}) - set(STATES):
        raise SynthesisError(f"unknown lander states {sorted(set(bits or {}) - set(STATES))} in "
                             "bits; "
                             f"the states are {list(STATES)}")
    b = {**pre.bits, **(bits or {})}
    bounds = landing_region(region)
    states = [State(n, *bounds[n], bits=b[n]) for n in STATES]
    controls = [Control("u1", LANDER_U1), Control("u2", LANDER_U2)]
    th = ("theta", pre.theta_pos)
    components = [
        Component(("px",), ("px", "vx", th, "u1", "u2"), "F_px"),
        Component(("py",), ("py", "vy", "u1", "u2"), "F_py"),
        Component(("vx",), ("vx", "theta", "omega", "u1", "u2"), "F_vx"),
        Component(("vy",), ("vy", "u1", "u2"), "F_vy"),
        Component(("theta",), ("theta", "omega", "u2"), "F_theta"),
        Component(("omega",), ("omega", "u2"), "F_omega"),
    ]
    tgt = dict(LANDING_TARGET if target is None else target)
    objective = Reach(target=tgt, safe={"py": (0.0, bounds["py"][1])})
    return build_problem(
        states, controls, objective, components=components, period=period,
        name="lunar_lander", mgr=mgr, order=LANDER_ORDER if order is None else order,
        to_system=lambda powers: to_action(powers[:, 0], powers[:, 1]),
        action_of=lander_action(to_action), env_id="redax/LunarLander-v0",
        env_kwargs=dict(pre.env_kwargs), idle=dict(IDLE), cost=fuel, reached_info="touched")


def fuel(c: Mapping[str, float]) -> float:
    """Gymnasium's fuel cost of one frame, `0.3 u1 + 0.03 |u2|`: the policy's preference among
    the allowed inputs (the side engines off where allowed, which also keeps a touchdown from
    spinning the lander for the rest of the held step)."""
    return 0.3 * main_power(c) + 0.03 * abs(float(c["u2"]))


def main_power(c: Mapping[str, float]) -> float:
    """The main engine power `c["u1"]`, checked to be one of LANDER_U1 (the controller hands
    back the power itself)."""
    p = float(c["u1"])
    if p not in LANDER_U1:
        raise ControllerError(f"u1 = {c['u1']!r} is not a main engine power of LANDER_U1 "
                              f"{LANDER_U1}")
    return p


def lander_sound() -> SoundBox:
    """Interval enclosure of the identified free-flight model (`redax.models.lander_model`): sound
    with respect to that model (and, by the cross-check in the tests, containing pymunk's steps)."""
    return SoundBox(lander_box)


def landing_region(region: Mapping[str, tuple[float, float]] | None = None
                   ) -> dict[str, tuple[float, float]]:
    """LANDING_REGION with some bounds replaced (unknown state names are refused)."""
    unknown = set(region or {}) - set(STATES)
    if unknown:
        raise SynthesisError(f"unknown lander states {sorted(unknown)} in region; the states "
                             f"are {list(STATES)}")
    return {**LANDING_REGION, **{n: (float(a), float(b)) for n, (a, b) in (region or {}).items()}}


def lander_model(region: Mapping[str, tuple[float, float]] | None = None) -> LanderModel:
    """The identified model over `landing_region(region)` (its bounds are the range of unread
    states)."""
    bounds = landing_region(region)
    return LanderModel(np.array([bounds[n] for n in STATES]))


def lander_action(to_action: PowersToAction
                  ) -> Callable[[Mapping[str, float]], np.ndarray]:
    """Lander controls `{u1: main power (one of LANDER_U1), u2: side power}` -> env action, via
    `to_action` (`envs.paper_to_action`)."""

    def action_of(c: Mapping[str, float]) -> np.ndarray:
        return np.asarray(to_action(main_power(c), float(c["u2"])), dtype=np.float64)

    return action_of


def lander_empirical(k: int = 4, relative: float = 0.05) -> Empirical:
    """The empirical over-approximator used for the lander (corners, centre, k random points;
    the bounding box inflated by `relative` times its width)."""
    return Empirical(k=k, relative=relative)
