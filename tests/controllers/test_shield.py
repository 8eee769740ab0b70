"""The shield on a Dubins safety controller (stay in the domain, avoid an obstacle): random
agents, continuous or discrete, never leave the invariant set; interventions are recorded and
counted; `check_env` passes on shielded environments."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs
from controllers import ControllerPolicy, ControllerShield, sample_winning
from redax import ControllerError, SafetyGame
from redax.abstraction.samplers import Exhaustive
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, predecessor

OBSTACLE = ((0.4, 1.0), (-0.8, 0.6))


@pytest.fixture(scope="module")
def safety():
    problem = dubins_problem(bits=7, obstacles=[OBSTACLE])
    comps = abstract_problem(problem, envs.DubinsSimulator(), Exhaustive(), dubins_sound(),
                             executor="serial")
    result = SafetyGame(predecessor(problem, comps), problem.safe()).run(progress=False)
    assert result.fixed_point and result.controller is not None
    return problem, result.controller


def _env(controller, **kw):
    # the target is the obstacle itself: obstacles are checked first, so runs never "succeed"
    return envs.DubinsEnv(obstacles=[OBSTACLE], target=OBSTACLE,
                          initial_state=lambda rng: sample_winning(controller, 1, rng=rng)[0],
                          **kw)


def _run_random_agent(shield, episodes: int, steps: int, seed: int) -> tuple[int, int]:
    policy = shield.policy
    shield.action_space.seed(seed)
    visited = interventions = 0
    scale = np.array([0.5, 3.0])
    for ep in range(episodes):
        obs, info = shield.reset(seed=seed + ep)
        assert info["shield"]["winning"]
        for _ in range(steps):
            indices = policy.allowed_indices(obs)
            allowed = policy.actions[indices]
            proposed = shield.action_space.sample()
            near = proposed if shield.discrete else int(np.argmin(np.sum(
                ((policy.actions - proposed) / scale) ** 2, axis=1)))
            obs, _, term, trunc, info = shield.step(proposed)
            rec = info["shield"]
            applied = policy.actions[rec["applied"]] if shield.discrete else rec["applied"]
            assert not rec["outside"]
            assert any(np.array_equal(applied, a) for a in allowed)
            # an intervention exactly when the proposed action's control value is not allowed
            assert rec["intervened"] == (near not in indices)
            if not rec["intervened"]:
                np.testing.assert_array_equal(applied, policy.actions[near])
            assert not term and not trunc and info["reason"] is None
            assert policy.is_winning(obs)
            interventions += rec["intervened"]
            assert rec["interventions"] == shield.interventions
            visited += 1
    return visited, interventions


def test_shield_keeps_random_continuous_agent_safe(safety):
    problem, c = safety
    shield = ControllerShield(_env(c, physical_actions=True), c, action_map=problem.action_of)
    total0 = shield.total_interventions
    visited, interventions = _run_random_agent(shield, episodes=15, steps=80, seed=100)
    assert visited == 15 * 80
    assert interventions == shield.total_interventions - total0
    assert 0 < interventions < visited  # the agent's control value is allowed on some steps


def test_shield_discrete_agent_and_nearest_replacement(safety):
    problem, c = safety
    shield = ControllerShield(_env(c, physical_actions=True), c, action_map=problem.action_of,
                              discrete=True)
    assert shield.action_space == gym.spaces.Discrete(6)
    visited, interventions = _run_random_agent(shield, episodes=10, steps=60, seed=7)
    assert 0 < interventions < visited  # most random inputs are allowed, some are not
    obs, _ = shield.reset(seed=1)
    allowed = shield.policy.allowed_indices(obs)
    scale = np.array([0.5, 3.0])
    for j in range(6):
        applied, rec = shield.shielded(j)
        if j in allowed:
            assert not rec["intervened"] and rec["applied"] == j
        else:
            acts = shield.policy.actions
            d = np.sum(((acts[allowed] - acts[j]) / scale) ** 2, axis=1)
            assert rec["intervened"] and rec["applied"] == allowed[int(np.argmin(d))]
        np.testing.assert_array_equal(applied, shield.policy.actions[rec["applied"]])


def test_allowed_action_passes_unchanged(safety):
    problem, c = safety
    shield = ControllerShield(_env(c, physical_actions=True), c, action_map=problem.action_of)
    obs, _ = shield.reset(seed=3)
    j = shield.policy.allowed_indices(obs)[-1]
    _, _, _, _, info = shield.step(shield.policy.actions[j].copy())
    assert not info["shield"]["intervened"] and shield.interventions == 0
    np.testing.assert_array_equal(info["shield"]["applied"], shield.policy.actions[j])


def test_outside_the_winning_set(safety):
    problem, c = safety
    losing = np.array([1.9, 0.0, 0.0])  # heading out at the border: lost
    assert not c.is_winning_point(losing)
    passing = ControllerShield(envs.DubinsEnv(physical_actions=True), c,
                               action_map=problem.action_of)
    _, info = passing.reset(options={"state": losing})
    assert info["shield"]["winning"] is False
    _, _, _, _, info = passing.step(np.array([0.5, 0.0]))
    assert info["shield"]["outside"] and not info["shield"]["intervened"]
    strict = ControllerShield(envs.DubinsEnv(physical_actions=True), c,
                              action_map=problem.action_of, on_outside="raise")
    strict.reset(options={"state": losing})
    with pytest.raises(ControllerError, match="outside the winning set"):
        strict.step(np.array([0.5, 0.0]))
    with pytest.raises(ControllerError, match="reset"):
        ControllerShield(envs.DubinsEnv(physical_actions=True), c,
                         action_map=problem.action_of).step(np.array([0.5, 0.0]))


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped")
def test_check_env_passes_on_shielded_envs(safety):
    _, c = safety
    normalized = ControllerPolicy(c, action_map=lambda u: envs.DubinsEnv.control_to_action(
        np.array([u["v"], u["omega"]])))
    check_env(ControllerShield(envs.DubinsEnv(), normalized), skip_render_check=True)
    check_env(ControllerShield(envs.DubinsEnv(), normalized, discrete=True),
              skip_render_check=True)
