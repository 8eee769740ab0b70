"""Stable-Baselines3 (the `rl` extra, where installed): the policy as a model in
`evaluate_policy`, from winning starts and from default resets through the fallback, and a
short PPO under the shield in a SubprocVecEnv with spawn: under a reach controller's shield
every episode from the winning set reaches the target, whatever the agent learnt."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401  (registers redax/Dubins-v0 in spawned processes too)
from controllers import ControllerPolicy, ControllerShield, sample_winning

sb3 = pytest.importorskip("stable_baselines3",
                          reason="stable-baselines3 is not installed (pip install -e '.[rl]')")
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import SubprocVecEnv  # noqa: E402


class Starts:
    """Picklable initial states: uniform in the winning set."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = points

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        return self.points[rng.integers(len(self.points))]


def _shielded(starts: Starts, policy: ControllerPolicy) -> gymnasium.Env:
    return ControllerShield(gymnasium.make("redax/Dubins-v0", initial_state=starts), policy)


@pytest.fixture(scope="module")
def setup(dubins):
    policy = ControllerPolicy.for_env(dubins.controller, gymnasium.make("redax/Dubins-v0"))
    return policy, Starts(sample_winning(dubins.controller, 2000, rng=0))


def test_evaluate_policy_with_the_policy_as_model(setup, dubins):
    policy, starts = setup
    env = Monitor(gymnasium.make("redax/Dubins-v0", initial_state=starts))
    returns, lengths = evaluate_policy(policy, env, n_eval_episodes=30,
                                       return_episode_rewards=True)
    assert all(n <= dubins.result.steps for n in lengths)
    assert all(r == 100 - n for r, n in zip(returns, lengths, strict=True))  # every run lands


def test_evaluate_policy_from_default_resets_through_the_fallback(dubins):
    env = gymnasium.make("redax/Dubins-v0")
    idle = env.unwrapped.action_of_controls({"v": 0.25, "omega": 0.0})
    policy = ControllerPolicy.for_env(dubins.controller, env, on_outside="fallback",
                                      fallback_action=idle)
    returns, lengths = evaluate_policy(policy, Monitor(env), n_eval_episodes=20,
                                       return_episode_rewards=True)
    assert len(returns) == 20 and all(n >= 1 for n in lengths)


def test_ppo_under_the_shield_in_spawned_processes(setup):
    policy, starts = setup
    vec = make_vec_env(_shielded, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                       vec_env_kwargs={"start_method": "spawn"},
                       env_kwargs={"starts": starts, "policy": policy})
    try:
        model = sb3.PPO("MlpPolicy", vec, n_steps=64, batch_size=64, n_epochs=1, seed=0)
        model.learn(256)
    finally:
        vec.close()
    env = _shielded(starts, policy)
    returns, lengths = evaluate_policy(model, Monitor(env), n_eval_episodes=20,
                                       return_episode_rewards=True)
    assert all(r == 100 - n for r, n in zip(returns, lengths, strict=True))
    assert 0 <= env.total_interventions <= sum(lengths)
