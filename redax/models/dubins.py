"""Ready-made abstraction set-ups of the paper's examples (pure math: numpy and
redax.core.interval).

Dubins vehicle (paper, section 2), state (px, py, theta) on [-2, 2]^2 x [-pi, pi) with theta
periodic, controls v in {0.25, 0.5}, omega in {-1.5, 0, 1.5}, L = 1.4:

    px+ = px + v cos(theta),   py+ = py + v sin(theta),   theta+ = theta + (v / L) sin(omega).

`DubinsModel` is these dynamics behind the simulator protocol, `dubins_box` their sound interval
enclosure, `dubins_declarations` the vehicle in `redax.pipeline.system`'s terms (with the paper's
decomposed interfaces F_x, F_y, F_theta), and `dubins_problem` the reach(-avoid) problem over
them. Any system
with the same state and control names (e.g. the Dubins simulator of the environments) can stand
in for `DubinsModel`: a `SoundBox` reads only its names and bounds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from redax.abstraction.build import InterfaceSpec
from redax.abstraction.overapprox import SoundBox
from redax.core.bdd import Manager
from redax.core.interval import Interval, cos, sin, stack
from redax.pipeline.problem import Problem
from redax.pipeline.system import Component, Control, Reach, State, build_problem

DUBINS_LENGTH = 1.4
DUBINS_V = (0.25, 0.5)
DUBINS_OMEGA = (-1.5, 0.0, 1.5)


class DubinsModel:
    """The Dubins dynamics as a batched simulator (theta wrapped into [-pi, pi))."""

    state_names = ("px", "py", "theta")
    control_names = ("v", "omega")
    periodic = (False, False, True)

    def __init__(self, length: float = DUBINS_LENGTH) -> None:
        self.length = float(length)
        self.state_bounds = np.array([[-2.0, 2.0], [-2.0, 2.0], [-np.pi, np.pi]])
        self.control_bounds = np.array([[0.0, 0.5], [-1.5, 1.5]])

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int = 1) -> np.ndarray:
        """`steps` applications of the dynamics to (N, 3) states under (N, 2) controls."""
        x = np.array(states, dtype=float)
        v, w = controls[:, 0], controls[:, 1]
        for _ in range(steps):
            th = x[:, 2]
            x = np.stack([x[:, 0] + v * np.cos(th), x[:, 1] + v * np.sin(th),
                          th + v / self.length * np.sin(w)], axis=1)
        x[:, 2] = np.mod(x[:, 2] + np.pi, 2 * np.pi) - np.pi
        return x


def dubins_box(x: Interval, u: np.ndarray, length: float = DUBINS_LENGTH) -> Interval:
    """Sound enclosure of one Dubins step of the boxes `x` (N, 3) under controls `u` (N, 2);
    theta+ is left unwrapped."""
    px, py, th = x[:, 0], x[:, 1], x[:, 2]
    v, w = u[:, 0], u[:, 1]
    turn = Interval(v) * sin(w) * (1.0 / length)
    return stack([px + Interval(v) * cos(th), py + Interval(v) * sin(th), th + turn], axis=1)


def dubins_declarations(bits: int = 7) -> tuple[list[State], list[Control], list[Component]]:
    """The Dubins vehicle in `redax.pipeline.system`'s terms: (px, py, theta) with `bits` bits each,
    theta periodic; controls v, omega; the paper's components F_x: (px, theta, v) -> px+,
    F_y: (py, theta, v) -> py+, F_theta: (theta, v, omega) -> theta+ (omega hidden in the
    first two)."""
    states = [State("px", -2.0, 2.0, bits=bits), State("py", -2.0, 2.0, bits=bits),
              State("theta", -np.pi, np.pi, bits=bits, periodic=True)]
    controls = [Control("v", DUBINS_V), Control("omega", DUBINS_OMEGA)]
    components = [Component(("px",), ("px", "theta", "v"), "F_x"),
                  Component(("py",), ("py", "theta", "v"), "F_y"),
                  Component(("theta",), ("theta", "v", "omega"), "F_theta")]
    return states, controls, components


def dubins_specs(bits: int = 7) -> list[InterfaceSpec]:
    """The interface specs of `dubins_declarations` (F_x, F_y, F_theta)."""
    return list(dubins_problem(bits).specs.values())


def _pair(bounds: Sequence[float]) -> tuple[float, float]:
    lo, hi = bounds
    return lo, hi


def dubins_problem(bits: int = 7, obstacles: Sequence[Sequence[Sequence[float]]] = (),
                   target: Sequence[Sequence[float]] = ((-0.4, 0.4), (-0.4, 0.4)),
                   mgr: Manager | None = None) -> Problem:
    """The paper's Dubins vehicle: reach `target` (px, py box, any theta), avoiding the
    `obstacles` ((px, py) boxes), with `bits` bits per state; the environment is made with
    `physical_actions=True`, so an action is the control (v, omega) itself."""
    states, controls, components = dubins_declarations(bits)
    objective = Reach(target={"px": _pair(target[0]), "py": _pair(target[1])},
                      avoid=[{"px": _pair(ob[0]), "py": _pair(ob[1])} for ob in obstacles])
    return build_problem(
        states, controls, objective, components=components, name="dubins", mgr=mgr,
        action_of=dubins_action, env_id="redax/Dubins-v0",
        idle={"v": DUBINS_V[0], "omega": 0.0},
        env_kwargs={"physical_actions": True, "target": [list(target[0]), list(target[1])],
                    "obstacles": [[list(a), list(b)] for a, b in obstacles]})


def dubins_action(c: Mapping[str, float]) -> np.ndarray:
    """Dubins controls `{v, omega}` -> the action of the env made with physical actions."""
    return np.array([c["v"], c["omega"]], dtype=np.float64)


def dubins_sound() -> SoundBox:
    """The sound interval over-approximation of one Dubins step."""
    return SoundBox(dubins_box)
