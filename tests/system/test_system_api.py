"""The high-level API of `redax.pipeline.system`: declarations, bad input, objectives, and that a
synthesized controller steers its own model (real CUDD)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redax import Manager, OutOfDomainError, SpaceError, SynthesisError, UnknownVariableError
from redax.models.classic import pendulum_box, pendulum_step
from redax.pipeline.system import (
    ODE,
    Component,
    Control,
    Enclosure,
    Reach,
    ReachAndStay,
    Safety,
    State,
    build_problem,
    synthesize_controller,
)


def _f(x, u):
    return np.column_stack([x[:, 1], u[:, 0]])


STATES = [State("p", -1, 1, eta=0.05), State("v", -1, 1, eta=0.05)]
CONTROLS = [Control.grid("u", -1, 1, 5)]
ODE_ = ODE(_f, tau=0.4, L=np.array([[0.0, 1.0], [0.0, 0.0]]), disturbance=0.01)


def test_bad_declarations_name_the_variable():
    with pytest.raises(SpaceError, match="state 'p' needs finite bounds lb < ub"):
        State("p", 1, 1, bits=3)
    with pytest.raises(SpaceError, match="state 'p': give exactly one of bits and eta"):
        State("p", 0, 1)
    with pytest.raises(SpaceError, match="control 'u' has an empty set"):
        Control("u", ())
    with pytest.raises(SpaceError, match="'p'.*does not divide"):
        build_problem([State("p", -1, 1, eta=0.3)], CONTROLS, Reach({"p": (0, 0.1)}))
    with pytest.raises(UnknownVariableError, match="component F_p names \\['w'\\]"):
        build_problem(STATES, CONTROLS, Reach({"p": (0, 0.1)}),
                      components=[Component(("p",), ("p", "w")), Component(("v",), ("v",))])
    with pytest.raises(SynthesisError, match="every state exactly once"):
        build_problem(STATES, CONTROLS, Reach({"p": (0, 0.1)}),
                      components=[Component(("p",), ("p", "v"))])


def test_uneven_controls_live_on_indices_and_keep_their_values():
    c = Control("u", (0.0, 1.0, 5.0))
    assert c.space().ncells() == 3 and c.value(np.array([0, 2])).tolist() == [0.0, 5.0]
    assert Control.grid("u", -2, 2, 5).value(np.array([-2.0, 1.0])).tolist() == [-2.0, 1.0]


def _drift(x, u):
    return u[:, :1]


def test_uneven_control_values_come_back_from_the_controller(tmp_path):
    """x+ = x + u on [0, 8] with u in {-2, -.5, 0}: the controller, its policy, the problem's
    action map and a saved copy all speak in the declared values, not their indices."""
    from controllers import ControllerPolicy
    from redax.synthesis.controller_files import load_controller, save_controller

    sol = synthesize_controller([State("x", 0.0, 8.0, bits=3)],
                                [Control("u", (-2.0, -0.5, 0.0))],
                                ODE(_drift, tau=1.0, L=np.zeros((1, 1))),
                                Reach({"x": (0.0, 3.0)}), progress=False, executor="serial")
    ctrl = sol.controller
    space = ctrl.controls["u"]
    assert space.values == (-2.0, -0.5, 0.0) and space.points.tolist() == [0.0, 1.0, 2.0]
    assert ctrl.inputs() == [{"u": -2.0}, {"u": -0.5}, {"u": 0.0}]
    assert all(isinstance(u["u"], float) for u in ctrl.inputs())
    assert ctrl.allowed_inputs_point([3.5]) == [{"u": -2.0}]
    assert ctrl.allowed_inputs_point([1.5]) == [{"u": -0.5}, {"u": 0.0}]
    assert ctrl.allowed_inputs(ctrl.cell([7.5])) == [{"u": -2.0}]
    assert sol.problem.action_of({"u": -0.5}).tolist() == [-0.5]
    with pytest.raises(OutOfDomainError, match=r"u = \[1\.0\] is not one of the values"):
        sol.problem.action_of({"u": 1})  # an index is no value
    assert ControllerPolicy(ctrl).actions.reshape(-1).tolist() == [-2.0, -0.5, 0.0]
    save_controller(tmp_path / "c.redax", ctrl)
    back = load_controller(tmp_path / "c.redax")
    assert back.controls["u"] == space and back.inputs() == ctrl.inputs()
    assert back.allowed_inputs_point([1.5]) == [{"u": -0.5}, {"u": 0.0}]


def test_reach_controller_steers_the_exact_flow_into_the_target():
    sol = synthesize_controller(STATES, CONTROLS, ODE_, Reach({"p": (-.2, .2), "v": (-.2, .2)}),
                                progress=False, executor="serial")
    assert sol.sound and sol.game.fixed_point
    ctrl = sol.controller
    rng = np.random.default_rng(0)
    win = [x for x in rng.uniform(-1, 1, (400, 2)) if ctrl.is_winning_point(x)]
    assert len(win) > 100
    for x in win[:50]:
        level = ctrl.level_point(x)
        while level > 0:                                 # the level falls at every step
            u = ctrl.allowed_inputs_point(x)[0]["u"]
            x = x + 0.4 * np.array([x[1] + 0.2 * u, u])  # the exact flow over tau, u held
            level, was = ctrl.level_point(x), level
            assert level < was
        assert abs(x[0]) <= 0.2 and abs(x[1]) <= 0.2


def test_decomposed_components_give_a_coarser_but_sound_abstraction():
    comps = [Component(("p",), ("p", "v", "u")), Component(("v",), ("v", "u"))]
    mgr = Manager()
    whole = synthesize_controller(STATES, CONTROLS, ODE_, Safety({"p": (-.8, .8)}), mgr=mgr,
                                  progress=False, executor="serial")
    split = synthesize_controller(STATES, CONTROLS, ODE_, Safety({"p": (-.8, .8)}), mgr=mgr,
                                  components=comps, progress=False, executor="serial")
    assert set(split.interfaces) == {"F_p", "F_v"}
    w, s = whole.game.winning.pred, split.game.winning.pred
    assert (s & ~w) == whole.problem.mgr.false      # decomposition only loses states
    assert split.game.winning.count() > 0


def test_reach_and_stay_keeps_the_pendulum_upright_on_its_model():
    states = [State("theta", -math.pi, math.pi, bits=7, periodic=True),
              State("omega", -8, 8, bits=7)]
    box = {"theta": (-0.3, 0.3), "omega": (-1.0, 1.0)}
    sol = synthesize_controller(states, [Control.grid("torque", -2, 2, 5)],
                                Enclosure(pendulum_box), ReachAndStay(box), period=2,
                                progress=False, executor="serial")
    ctrl, z = sol.controller, sol.stay.winning
    assert sol.stay.fixed_point and z.count() > 0 and sol.game.winning.count() > z.count()
    rng = np.random.default_rng(1)
    starts = [x for x in rng.uniform([-3, -1], [3, 1], (100, 2)) if ctrl.is_winning_point(x)]
    assert len(starts) > 50
    for x in starts:
        entered = None
        for k in range(150):
            u = np.array([[ctrl.allowed_inputs_point(x)[0]["torque"]]])
            x = pendulum_step(pendulum_step(x[None], u), u)[0]
            x[0] = (x[0] + math.pi) % (2 * math.pi) - math.pi
            inside = abs(x[0]) <= 0.3 and abs(x[1]) <= 1.0
            in_z = entered is None and ctrl.level_point(x) == 0
            entered = k if in_z else entered
            assert entered is None or inside      # once in the invariant set, always upright
        assert entered is not None


def test_a_component_may_read_a_state_at_fewer_bits_and_its_controls_mapped():
    states = [State("p", -1, 1, bits=5), State("v", -1, 1, bits=5)]
    comps = [Component(("p",), ("p", ("v", 3), "u")), Component(("v",), ("v", "u"))]
    pb = build_problem(states, CONTROLS, Reach({"p": (-.5, .5)}), components=comps,
                       to_system=lambda c: 2 * c)
    assert pb.specs["F_p"].inputs["v"][1] == 3 and pb.specs["F_v"].inputs["v"][1] == 5
    assert np.array_equal(pb.specs["F_p"].to_controls({"u": np.array([-1.0, 0.5])}),
                          [[-2.0], [1.0]])
    for bad in (("v", 6), ("v", 0)):
        with pytest.raises(SpaceError, match="reads v at"):
            build_problem(states, CONTROLS, Reach({"p": (-.5, .5)}),
                          components=[Component(("p",), ("p", bad, "u")), comps[1]])
