"""The paper's lunar lander (appendix "Lunar Lander") as a synthesis problem.

State `(px, py, vx, vy, theta, omega)` in the environment's normalized units, controls `u1`
(main engine power, an index into LANDER_U1) and `u2` (side engine power in LANDER_U2), and six
interfaces with the paper's heterogeneous bits, held for `period` frames:

    F_px: (px, vx, theta, u) -> px+      F_vx: (vx, theta, omega, u) -> vx+
    F_py: (py, vy, theta, u) -> py+      F_vy: (vy, theta, omega, u) -> vy+
    F_theta: (theta, omega, u2) -> theta+   F_omega: (omega, u2) -> omega+

Nothing here imports the environment: the map from engine powers to actions is passed in.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from redax.abstraction import InterfaceSpec
from redax.bdd import Manager
from redax.errors import SynthesisError
from redax.overapprox import Empirical
from redax.problem import NEXT, Problem, declare_by_sharing
from redax.spaces import DiscreteSet, DynamicCover, EmbeddedGrid

LANDER_U1 = (0.0, 0.66, 0.83, 1.0)
LANDER_U2 = (-0.5, 0.0, 0.5)
LANDER_REGION = {"px": (-1.0, 1.0), "py": (0.0, 1.3), "vx": (-1.0, 1.0), "vy": (-1.0, 1.0),
                 "theta": (-np.pi / 5, np.pi / 5), "omega": (-0.6, 0.6)}
LANDER_TARGET = {"px": (-0.1, 0.1), "py": (0.05, 0.15), "theta": (-0.15, 0.15),
                 "vy": (-0.2, 0.3)}

LANDER_PRESETS: dict[str, dict[str, Any]] = {
    # (bits of the state in each interface), following the paper's table of heterogeneous grids
    "paper": {"px": 8, "py": 8, "v": 6, "theta": 5, "theta_pos": 3, "omega": 4},
    # Measured for LANDER_TARGET (shifted grids, lander_empirical(), 9 frames, 2 shared cores):
    # 2-4 min abstraction, 3 s synthesis; the basin grows 4.98e6 -> 7.63e6 -> 8.27e6 -> 8.32e6
    # states, then stalls (fixed point after 6 iterations); 100% of 200 closed-loop runs from it
    # reach the target. It stalls because a cell maps to ~3.7 py, ~2.5 vy, ~4 theta cells (two
    # shifted coarse grids lose the fine precision of coupled inputs), not by a bug. 5 py bits
    # leave the target's py range one cell wide (nothing is won); (6, 6, 5, 5, 3, 4) bits win one
    # ring of cells only; 7 px or vy bits or a 12-frame period cost more and stall as early;
    # 5 omega bits miss successors (the side-engine torque depends on the hidden theta).
    "small": {"px": 6, "py": 7, "v": 6, "theta": 5, "theta_pos": 3, "omega": 4},
    # The former "small" grid (seconds): enough for a large descent box such as
    # px (-.4, .4), py (.15, .6), vy (-.6, .4), not for LANDER_TARGET.
    "tiny": {"px": 5, "py": 5, "v": 4, "theta": 4, "theta_pos": 2, "omega": 3},
}


def lander_problem(to_action: Callable[[np.ndarray, np.ndarray], np.ndarray],
                   preset: str = "small", period: int = 9,
                   target: Mapping[str, tuple[float, float]] | None = None,
                   mgr: Manager | None = None) -> Problem:
    """The paper's lunar lander with its table of heterogeneous bits and a `period`-frame step.

    `to_action(u1, u2)` maps the paper's engine powers to environment actions (pass
    `envs.paper_to_action`). Controls: `u1` indexes LANDER_U1 (a `DiscreteSet(4)`), `u2` is a
    point of `EmbeddedGrid(3, -.5, .5)`.
    """
    if preset not in LANDER_PRESETS:
        raise SynthesisError(f"unknown lander preset {preset!r}; use one of {list(LANDER_PRESETS)}")
    b = LANDER_PRESETS[preset]
    mgr = Manager() if mgr is None else mgr
    sp = {n: DynamicCover(*LANDER_REGION[n]) for n in LANDER_REGION}
    u1, u2 = DiscreteSet(len(LANDER_U1)), EmbeddedGrid(3, LANDER_U2[0], LANDER_U2[-1])
    u1_values = np.asarray(LANDER_U1)

    def to_controls(c: Mapping[str, np.ndarray]) -> np.ndarray:
        return to_action(u1_values[np.asarray(c["u1"], dtype=np.int64)], np.asarray(c["u2"]))

    hidden_u1 = {"u1": tuple(range(len(LANDER_U1)))}

    def spec(inputs: dict[str, Any], out: str, bits: int, hidden: dict | None = None
             ) -> InterfaceSpec:
        return InterfaceSpec(inputs=inputs, outputs={out + NEXT: (sp[out], bits)}, period=period,
                             hidden_controls=hidden or {}, to_controls=to_controls)

    specs = {
        "F_px": spec({"px": (sp["px"], b["px"]), "vx": (sp["vx"], b["v"]),
                      "theta": (sp["theta"], b["theta_pos"]), "u1": u1, "u2": u2}, "px", b["px"]),
        "F_py": spec({"py": (sp["py"], b["py"]), "vy": (sp["vy"], b["v"]),
                      "theta": (sp["theta"], b["theta_pos"]), "u1": u1, "u2": u2}, "py", b["py"]),
        "F_vx": spec({"vx": (sp["vx"], b["v"]), "theta": (sp["theta"], b["theta"]),
                      "omega": (sp["omega"], b["omega"]), "u1": u1, "u2": u2}, "vx", b["v"]),
        "F_vy": spec({"vy": (sp["vy"], b["v"]), "theta": (sp["theta"], b["theta"]),
                      "omega": (sp["omega"], b["omega"]), "u1": u1, "u2": u2}, "vy", b["v"]),
        "F_theta": spec({"theta": (sp["theta"], b["theta"]), "omega": (sp["omega"], b["omega"]),
                         "u2": u2}, "theta", b["theta"], hidden_u1),
        "F_omega": spec({"omega": (sp["omega"], b["omega"]), "u2": u2}, "omega", b["omega"],
                        hidden_u1),
    }
    declare_by_sharing(mgr, list(specs.values()))
    bits = {"px": b["px"], "py": b["py"], "vx": b["v"], "vy": b["v"], "theta": b["theta"],
            "omega": b["omega"]}
    tgt = dict(LANDER_TARGET if target is None else target)

    return Problem(
        name="lunar_lander", mgr=mgr, states=sp, controls={"u1": u1, "u2": u2}, bits=bits,
        specs=specs, target_box=tgt, action_of=lander_action(to_action), period=period,
        env_id="redax/LunarLander-v0",
        env_kwargs={"target": [list(tgt.get(n, LANDER_REGION[n])) for n in LANDER_REGION]},
    )


def lander_action(to_action: Callable[[np.ndarray, np.ndarray], np.ndarray]
                  ) -> Callable[[Mapping[str, float]], np.ndarray]:
    """Lander controls `{u1: index into LANDER_U1, u2: power}` -> env action, via `to_action`
    (`envs.paper_to_action`)."""

    def action_of(c: Mapping[str, float]) -> np.ndarray:
        return np.asarray(to_action(LANDER_U1[int(c["u1"])], float(c["u2"])), dtype=np.float64)

    return action_of


def lander_empirical(k: int = 4, relative: float = 0.05) -> Empirical:
    """The empirical over-approximator used for the lander (corners, centre, k random points;
    the bounding box inflated by `relative` times its width)."""
    return Empirical(k=k, relative=relative)
