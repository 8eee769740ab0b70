"""An empty winning set says where it came from: the step it shrank to nothing and the
component that blocks; a controller counts its BDD nodes."""

from __future__ import annotations

import re

import numpy as np

from redax.pipeline.system import (
    ODE,
    Component,
    Control,
    Reach,
    Safety,
    State,
    synthesize_controller,
)


def _push(x, u):
    """p' = v, v' = u: every control moves v, and p drifts with it."""
    return np.column_stack([x[:, 1], u[:, 0]])


def test_a_safety_game_that_loses_everything_names_the_step_and_the_component():
    """v' = u with u in {0.5, 1} always speeds up: v leaves its domain within a few steps,
    and p drifts out with it: both components block at the top of their grids, and the safe
    set empties step by step. The report names the step with no state left, and lists the
    components by the share of their cells where every control blocks, largest first."""
    sol = synthesize_controller([State("p", -1, 1, bits=3), State("v", -1, 1, bits=3)],
                                [Control("u", (0.5, 1.0))],
                                ODE(_push, tau=0.5, L=np.array([[0.0, 1.0], [0.0, 0.0]])),
                                Safety({"p": (-1, 1), "v": (-1, 1)}), progress=False,
                                executor="serial",
                                components=[Component(("p",), ("p", "v")),
                                            Component(("v",), ("v", "u"))])
    report = sol.why_empty()
    assert report is not None
    steps = [r.step for r in sol.game.trace if r.states == 0]
    assert steps and f"no state was left after game step {steps[0]}" in report
    rows = report.splitlines()[2:]
    assert sorted(r.split(":")[0].strip() for r in rows) == ["F_p", "F_v"]
    shares = [int(a.replace(",", "")) / int(b.replace(",", ""))
              for a, b in (re.search(r"blocks on ([\d,]+) of ([\d,]+) cells", r).groups()
                           for r in rows)]
    assert shares == sorted(shares, reverse=True) and shares[0] > 0


def test_a_winning_controller_has_no_report_and_counts_its_nodes():
    sol = synthesize_controller([State("p", -1, 1, bits=3), State("v", -1, 1, bits=3)],
                                [Control("u", (-1.0, 0.0, 1.0))],
                                ODE(_push, tau=0.25, L=np.array([[0.0, 1.0], [0.0, 0.0]])),
                                Reach({"p": (-0.5, 0.5), "v": (-0.5, 0.5)}), progress=False,
                                executor="serial")
    assert sol.why_empty() is None
    assert sol.controller.nodes == sol.controller.mgr.dag_size(sol.controller.allowed) > 1
