"""Tasks won by lasting to the time limit (CartPole-v1), Discrete actions, and what a
validation report says when nothing in it is applicable."""

from __future__ import annotations

import gymnasium
import numpy as np

from controllers import ControllerPolicy, survived, validate_from_reset
from redax.pipeline.system import ODE, Control, Reach, State, synthesize_controller


def test_a_run_that_lasts_to_the_time_limit_survives_and_one_that_falls_has_ended():
    """CartPole-v1, unmodified: pushing left for ever drops the pole (terminated, and
    CartPole gives no reason: "ended"); with a limit of 5 steps the same runs last (truncated:
    `survived`). No start was judged against a winning set: `all_met_spec` is not applicable."""
    left = lambda obs: 0  # noqa: E731
    falls = validate_from_reset(gymnasium.make("CartPole-v1"), left, episodes=3, success=survived)
    assert falls.successes == 0 and falls.reasons == ["ended"] * 3
    lasts = validate_from_reset(gymnasium.make("CartPole-v1", max_episode_steps=5), left,
                                episodes=3, success=survived)
    assert lasts.successes == 3 and lasts.reasons == ["truncated"] * 3
    assert lasts.steps == [5, 5, 5]
    assert falls.all_met_spec is None and "n/a" in falls.summary()


def _drift(x, u):
    return u[:, :1]


def test_the_action_map_given_to_synthesis_reaches_the_policy_and_discrete_actions_are_ints():
    """x+ = x + u, u in {-1.5, 1.5}: `action_of` maps u to Discrete(2)'s 0 and 1. The policy on the
    controller acts through it without being told again, and with a Discrete action space
    gives plain integers, which the space contains."""
    sol = synthesize_controller([State("x", 0.0, 8.0, bits=3)], [Control("u", (-1.5, 1.5))],
                                ODE(_drift, tau=1.0, L=np.zeros((1, 1))), Reach({"x": (3.0, 5.0)}),
                                progress=False, executor="serial",
                                action_of=lambda c: int(c["u"] > 0))
    space = gymnasium.spaces.Discrete(2)
    policy = ControllerPolicy(sol.controller, action_space=space)
    low, high = policy(np.array([0.5])), policy(np.array([7.5]))
    assert (int(low), int(high)) == (1, 0)
    assert space.contains(low) and space.contains(high)
    batch = policy(np.array([[0.5], [7.5]]))
    assert batch.shape == (2,) and batch.tolist() == [1, 0]
    plain = ControllerPolicy(sol.controller, action_map=lambda c: [c["u"]])
    assert plain(np.array([0.5])).tolist() == [1.5]  # a given map still wins
