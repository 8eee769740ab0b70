"""The landing problem's options: a region and bits that replace the preset's, checked."""

from __future__ import annotations

import numpy as np
import pytest

import envs
from redax import ControllerError, DiscreteSet, SynthesisError
from redax.models.lander import IDLE, LANDER_U1, LANDING_REGION, lander_model, lander_problem


def test_region_and_bits_replace_the_presets_and_nothing_else():
    pb = lander_problem(envs.paper_to_action, "small", region={"vx": (-0.25, 0.25)},
                        bits={"px": 7})
    assert (pb.states["vx"].lb, pb.states["vx"].ub) == (-0.25, 0.25)
    assert (pb.states["px"].lb, pb.states["px"].ub) == LANDING_REGION["px"]
    assert pb.bits["px"] == 7 and pb.bits["py"] == 6
    bounds = lander_model({"vx": (-0.25, 0.25)}).state_bounds
    assert np.array_equal(bounds[2], [-0.25, 0.25])
    assert np.array_equal(bounds[0], LANDING_REGION["px"])


@pytest.mark.parametrize("kwargs, word", [({"region": {"height": (0, 1)}}, "height"),
                                          ({"bits": {"spin": 4}}, "spin")])
def test_unknown_state_names_are_refused_by_name(kwargs, word):
    with pytest.raises(SynthesisError, match=word):
        lander_problem(envs.paper_to_action, "small", **kwargs)


def test_the_main_engine_control_speaks_in_powers():
    pb = lander_problem(envs.paper_to_action, "tiny")
    u1 = pb.controls["u1"]
    assert u1 == DiscreteSet(4, LANDER_U1)  # the indices 0..3 in 2 bits, named by the powers
    assert pb.idle == IDLE == {"u1": 0.0, "u2": 0.0}
    for p in LANDER_U1:
        want = envs.paper_to_action(p, 0.5)
        assert np.array_equal(pb.action_of({"u1": p, "u2": 0.5}), want)
        assert pb.cost({"u1": p, "u2": 0.5}) == pytest.approx(0.3 * p + 0.015)
    with pytest.raises(ControllerError, match=r"u1 = 2 is not a main engine power"):
        pb.action_of({"u1": 2, "u2": 0.0})  # an index (as earlier releases handed back)
