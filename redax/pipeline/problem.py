"""A synthesis problem: states, controls, decomposed dynamics specs and the objective's boxes.

A `Problem` holds what turns a simulator into a controller: the state and control variables, one
interface spec per component of the decomposed dynamics, the target (and avoided) boxes, the
period of one controller step in simulator steps, and how the controller meets its environment
(the map from control values to actions, the environment's id and options: plain data, no
Gymnasium). `declare_by_sharing` fixes the variable order before any BDD is built.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from redax.abstraction.build import InterfaceSpec
from redax.abstraction.build import declare_by_sharing as declare_by_sharing
from redax.core.bdd import Manager
from redax.core.interface import NEXT, Interface
from redax.core.spaces import Space
from redax.errors import SynthesisError


@dataclass
class Problem:
    """A reach (or reach-avoid) problem over decomposed dynamics.

    `states` / `controls`: variable -> space, in the environment's observation / the
    controller's control order; `bits`: the precision of each state in the controller's grid;
    `specs`: one interface spec per component; `target_box` / `avoid_boxes`: boxes over states
    (missing states are free); `period`: simulator (environment) steps per controller step;
    `action_of`: controller control values `{u: value}` -> environment action; `env_id`,
    `env_kwargs`: how to make the environment the controller is for; `idle`: the controls a
    policy falls back to outside the winning set (empty: none); `safe_box`: a box whose cells
    (inner) are the only safe ones besides the target (None: every cell); `cost`: the cost of
    a control `{u: value}`, by which a policy picks among the allowed inputs (None: the
    first); `reached_info`: the key of the environment's step info that says the target was
    reached (None: the policy's level 0).
    """

    name: str
    mgr: Manager
    states: dict[str, Space]
    controls: dict[str, Space]
    bits: dict[str, int]
    specs: dict[str, InterfaceSpec]
    target_box: dict[str, tuple[float, float]]
    action_of: Callable[[Mapping[str, float]], np.ndarray]
    avoid_boxes: list[dict[str, tuple[float, float]]] = field(default_factory=list)
    period: int = 1
    env_id: str = ""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    idle: dict[str, float] = field(default_factory=dict)
    safe_box: dict[str, tuple[float, float]] | None = None
    cost: Callable[[Mapping[str, float]], float] | None = None
    reached_info: str | None = None

    @property
    def state_pairs(self) -> list[tuple[str, str]]:
        return [(x, x + NEXT) for x in self.states]

    @property
    def states_total(self) -> int:
        """Number of cells of the controller's state grid."""
        return int(np.prod([s.ncells(self.bits[x]) for x, s in self.states.items()]))

    def target(self) -> Interface:
        """The cells whose closed box lies inside the target box (an under-approximation:
        reaching one is success)."""
        return Interface.box_sink(self.mgr, self.states, self.target_box, self.bits, inner=True)

    def avoid(self) -> Interface:
        """The cells whose closed box meets an avoid box (closed: a cell touching an obstacle
        at a face is avoided too)."""
        mgr = self.mgr
        bad = mgr.false
        for box in self.avoid_boxes:
            bad |= Interface.box_pred(mgr, self.states, box, self.bits, clip=True, closed=True)
        return Interface.sink(mgr, self.states, bad, self.bits)

    def safe(self) -> Interface | None:
        """The safe set of a reach-avoid game, None when nothing is avoided: the valid cells
        inside `safe_box` (all, without one) outside `avoid()`, and the target's cells, since
        the game ends there. A target meeting an avoided cell is refused."""
        if not self.avoid_boxes and self.safe_box is None:
            return None
        mgr = self.mgr
        bad, target = self.avoid().pred, self.target()
        if (target.pred & bad) != mgr.false:
            raise SynthesisError(f"the target box {self.target_box} meets the avoided boxes "
                                 f"{self.avoid_boxes}")
        inside = mgr.true if self.safe_box is None else Interface.box_pred(
            mgr, self.states, self.safe_box, self.bits, inner=True)
        return Interface.sink(mgr, self.states, (inside & ~bad) | target.pred, self.bits)
