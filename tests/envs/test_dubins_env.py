"""DubinsEnv: Gymnasium API, agreement with the simulator, options and terminations."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs
from envs import DubinsEnv, DubinsSimulator, EnvInputError


def test_check_env_emits_no_warnings() -> None:
    env = gym.make("redax/Dubins-v0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_make_by_id_and_with_module_prefix() -> None:
    env = gym.make("redax/Dubins-v0")
    assert isinstance(env.unwrapped, DubinsEnv)
    assert env.spec is not None and env.spec.max_episode_steps == 200
    env2 = gym.make("envs:redax/Dubins-v0", obstacles=[((1.0, 1.5), (1.0, 1.5))])
    assert env2.unwrapped.obstacles.shape == (1, 2, 2)
    assert envs.DubinsEnv is DubinsEnv


def test_env_agrees_with_simulator_over_a_rollout() -> None:
    env = DubinsEnv(target=((5.0, 6.0), (5.0, 6.0)))  # unreachable: a long rollout
    start = np.array([-1.5, -1.0, 0.3])
    obs, _ = env.reset(options={"state": start})
    sim, state = DubinsSimulator(), start[None, :]
    rng = np.random.default_rng(0)
    for _ in range(30):
        action = rng.uniform([0.0, -1.0], [0.2, 1.0])
        obs, _, terminated, _, _ = env.step(action)
        state = sim.step(state, env.action_to_control(action)[None, :])
        assert np.allclose(obs, state[0], rtol=0, atol=1e-9)
        assert not terminated


def test_seeded_resets_and_rollouts_are_reproducible() -> None:
    def rollout(seed: int) -> np.ndarray:
        env = DubinsEnv(obstacles=[((1.0, 1.5), (-0.5, 0.5))])
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        seq = [obs]
        for _ in range(10):
            obs, *_ = env.step(env.action_space.sample())
            seq.append(obs)
        return np.array(seq)

    assert np.array_equal(rollout(3), rollout(3))
    assert not np.array_equal(rollout(3), rollout(4))


def test_explicit_initial_state_and_its_checks() -> None:
    env = DubinsEnv(obstacles=[((1.0, 1.5), (1.0, 1.5))])
    obs, info = env.reset(options={"state": [1.9, -1.9, 3.5]})
    assert np.allclose(obs, [1.9, -1.9, 3.5 - 2 * np.pi])  # theta wraps into [-pi, pi)
    assert info == {"success": False, "reason": None}
    with pytest.raises(EnvInputError, match="px=2.5"):
        env.reset(options={"state": [2.5, 0.0, 0.0]})
    with pytest.raises(EnvInputError, match="obstacle"):
        env.reset(options={"state": [1.2, 1.2, 0.0]})
    with pytest.raises(EnvInputError, match="finite"):
        env.reset(options={"state": [0.0, np.nan, 0.0]})


@pytest.mark.parametrize("action", [[1.5, 0.0], [0.5, -1.01], [np.nan, 0.0], [0.5]])
def test_bad_actions_raise(action) -> None:
    env = DubinsEnv()
    env.reset(seed=0)
    with pytest.raises(EnvInputError, match="action"):
        env.step(np.array(action))


def test_terminations() -> None:
    env = DubinsEnv(obstacles=[((1.0, 1.5), (-0.5, 0.5))])
    straight = np.array([1.0, 0.0])  # v = 0.5, omega = 0

    env.reset(options={"state": [-1.0, 0.0, 0.0]})
    results = [env.step(straight) for _ in range(2)]
    assert [r[2] for r in results] == [False, True]
    assert results[-1][4] == {"success": True, "reason": "target"}
    assert results[-1][1] == pytest.approx(99.0)

    env.reset(options={"state": [0.6, 0.0, 0.0]})
    _, reward, terminated, _, info = env.step(straight)
    assert terminated and info == {"success": False, "reason": "obstacle"}
    assert reward == pytest.approx(-101.0)

    env.reset(options={"state": [1.8, 1.8, np.pi / 2]})
    _, _, terminated, _, info = env.step(straight)
    assert terminated and info["reason"] == "out_of_domain" and not info["success"]


def test_without_a_target_only_the_border_and_obstacles_end_a_run() -> None:
    env = DubinsEnv(target=None, obstacles=[((1.0, 1.5), (-0.5, 0.5))])
    straight = np.array([1.0, 0.0])
    env.reset(options={"state": [-1.0, 0.0, 0.0]})  # through the default target box
    results = [env.step(straight) for _ in range(4)]
    assert [r[2] for r in results] == [False, False, False, True]
    assert results[-1][4] == {"success": False, "reason": "obstacle"}
    frame = DubinsEnv(target=None, render_mode="rgb_array")
    frame.reset(seed=0)
    assert frame.render().shape == (400, 400, 3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make("redax/Dubins-v0", target=None).unwrapped)
    assert [str(w.message) for w in caught] == []


def test_initial_state_distribution_options() -> None:
    env = DubinsEnv(obstacles=[((-2.0, 0.0), (-2.0, 2.0))])
    env.reset(seed=1)
    for _ in range(50):
        obs, _ = env.reset()
        assert obs[0] > 0.0 and not (abs(obs[0]) <= 0.4 and abs(obs[1]) <= 0.4)
    boxed = DubinsEnv(initial_state=[[1.0, 1.1], [1.0, 1.1], [0.0, 0.1]])
    obs, _ = boxed.reset(seed=2)
    assert np.all((obs >= [1.0, 1.0, 0.0]) & (obs <= [1.1, 1.1, 0.1]))
    fixed = DubinsEnv(initial_state=lambda rng: np.array([1.5, rng.uniform(1, 2), 0.0]))
    obs, _ = fixed.reset(seed=3)
    assert obs[0] == 1.5 and 1.0 <= obs[1] <= 2.0


def test_physical_actions_and_conversions() -> None:
    env = DubinsEnv(physical_actions=True)
    assert np.array_equal(env.action_space.high, [0.5, 1.5])
    env.reset(options={"state": [-1.0, -1.0, 0.0]})
    obs, *_ = env.step(np.array([0.5, 1.5]))
    expected = DubinsSimulator().step(np.array([[-1.0, -1.0, 0.0]]), np.array([[0.5, 1.5]]))
    assert np.array_equal(obs, expected[0])
    control = np.array([0.25, -1.5])
    assert np.array_equal(DubinsEnv.action_to_control(DubinsEnv.control_to_action(control)),
                          control)


def test_rgb_array_render_draws_the_scene() -> None:
    env = DubinsEnv(render_mode="rgb_array", obstacles=[((1.0, 1.5), (1.0, 1.5))])
    env.reset(options={"state": [-1.0, -1.0, 0.5]})
    env.step(np.array([1.0, 0.3]))
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 4  # target, obstacle, path, car


def test_human_render_does_not_crash_headless() -> None:
    env = DubinsEnv(render_mode="human")
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0]))
    assert env.render() is None
    env.close()
