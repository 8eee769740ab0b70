"""LunarLanderEnv: Gymnasium API, agreement with the simulator, landings, crashes."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from envs import REGION, EnvInputError, LanderSimulator, LunarLanderEnv
from envs import lander_physics as lp

OFF = np.array([-1.0, 0.0])  # all engines off
WIDE = np.array([[-2.0, 2.0], [-2.0, 2.5], [-3.0, 3.0], [-3.0, 3.0], [-3.2, 3.2], [-5.0, 5.0]])


def run(env: LunarLanderEnv, state, action, frames: int = 300):
    env.reset(options={"state": state})
    for frame in range(frames):
        obs, reward, terminated, truncated, info = env.step(np.asarray(action, dtype=float))
        if terminated:
            return frame, obs, reward, info
    return frames, obs, reward, info


def test_check_env_emits_no_warnings() -> None:
    assert isinstance(gym.make("envs:redax/LunarLander-v0").unwrapped, LunarLanderEnv)
    env = gym.make("redax/LunarLander-v0")
    assert env.spec is not None and env.spec.max_episode_steps == 1000
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_env_agrees_with_simulator_in_flight() -> None:
    env = LunarLanderEnv(region=WIDE)
    start = np.array([0.1, 1.2, 0.2, -0.1, 0.1, -0.2])
    obs, _ = env.reset(options={"state": start})
    sim, state = LanderSimulator(), start[None, :]
    rng = np.random.default_rng(0)
    for _ in range(60):
        action = rng.uniform(-1.0, 1.0, size=2)
        obs, _, terminated, _, info = env.step(action)
        state = sim.step(state, action[None, :])
        assert not terminated and info["leg_contact"] == (False, False)
        assert np.allclose(obs, state[0], rtol=0, atol=1e-9)
    multi = sim.step(start[None, :], np.array([[0.66, -0.8]]), steps=25)[0]
    env.reset(options={"state": start})
    for _ in range(25):
        obs, *_ = env.step(np.array([0.66, -0.8]))
    assert np.allclose(obs, multi, rtol=0, atol=1e-9)


def test_free_fall_for_one_second_in_the_env() -> None:
    env = LunarLanderEnv(region=WIDE)  # the paper's region stops at vy = -1 (7.5 m/s)
    start = np.array([0.0, 1.29, 0.0, 0.0, 0.0, 0.0])
    env.reset(options={"state": start})
    for _ in range(50):
        obs, _, terminated, _, _ = env.step(OFF)
        assert not terminated
    drop = -10.0 * (1 / 50) ** 2 * 50 * 51 / 2  # semi-implicit Euler: -5.1 world units
    assert obs[1] == pytest.approx(1.29 + drop / (lp.H / 2), abs=1e-9)
    assert obs[3] == pytest.approx(-10.0 * (lp.H / 2) / lp.FPS, abs=1e-9)


def test_seeded_episodes_are_reproducible_even_with_engine_noise() -> None:
    def rollout(seed: int) -> np.ndarray:
        env = LunarLanderEnv(engine_noise=1.0, region=WIDE)
        obs, _ = env.reset(seed=seed)
        seq = [obs]
        for _ in range(20):
            obs, *_ = env.step(np.array([0.8, 0.9]))
            seq.append(obs)
        return np.array(seq)

    assert np.array_equal(rollout(5), rollout(5))
    assert not np.array_equal(rollout(5), rollout(6))


def test_explicit_initial_state_and_its_checks() -> None:
    env = LunarLanderEnv()
    state = np.array([0.2, 0.7, 0.1, -0.2, 0.05, 0.1])
    obs, info = env.reset(options={"state": state})
    assert np.array_equal(obs, state) and info["reason"] is None
    with pytest.raises(EnvInputError, match="theta=0.9"):
        env.reset(options={"state": [0.0, 0.5, 0.0, 0.0, 0.9, 0.0]})
    with pytest.raises(EnvInputError, match="py=-0.1"):
        env.reset(options={"state": [0.0, -0.1, 0.0, 0.0, 0.0, 0.0]})
    with pytest.raises(EnvInputError, match="shape"):
        env.reset(options={"state": [0.0, 0.5]})
    obs, _ = env.reset(seed=0)
    assert np.all((obs >= REGION[:, 0]) & (obs <= REGION[:, 1]))


@pytest.mark.parametrize("action", [[1.2, 0.0], [0.0, -1.5], [np.nan, 0.0], [0.0, np.inf]])
def test_bad_actions_raise(action) -> None:
    env = LunarLanderEnv()
    env.reset(seed=0)
    with pytest.raises(EnvInputError, match="action"):
        env.step(np.array(action))


@pytest.mark.parametrize("action", [OFF, [0.2, 0.0]])
def test_soft_landing_on_the_pad_succeeds(action) -> None:
    frame, obs, reward, info = run(LunarLanderEnv(), [0.05, 0.05, 0.0, -0.05, 0.1, 0.0], action)
    assert info["reason"] == "landed" and info["success"] and reward == 100.0
    assert info["leg_contact"] == (True, True) and not info["hull_contact"]
    assert abs(obs[1]) < 0.01 and frame < 100


def test_landing_beside_the_pad_is_a_crash() -> None:
    _, _, reward, info = run(LunarLanderEnv(), [0.5, 0.05, 0.0, 0.0, 0.0, 0.0], OFF)
    assert info["reason"] == "outside_pad" and not info["success"] and reward == -100.0


def test_fast_touchdown_is_a_hard_landing() -> None:
    _, _, _, info = run(LunarLanderEnv(), [0.0, 0.3, 0.0, -0.3, 0.0, 0.0], OFF)
    assert info["reason"] == "hard_landing" and not info["success"]


def test_hull_touching_the_ground_is_a_crash() -> None:
    _, _, _, info = run(LunarLanderEnv(region=WIDE), [0.0, 0.1, 0.0, -0.1, 1.0, 0.0], OFF)
    assert info["reason"] == "hull_contact" and info["hull_contact"]


def test_leaving_the_region_is_out_of_bounds() -> None:
    frame, obs, reward, info = run(LunarLanderEnv(), [0.0, 1.25, 0.0, 0.5, 0.0, 0.0], OFF)
    assert info["reason"] == "out_of_bounds" and obs[1] > 1.3 and frame < 10
    assert reward == -100.0


def test_reaching_a_target_box_succeeds() -> None:
    target = np.array([[-0.1, 0.1], [1.2, 1.3], [-1, 1], [-8, 0.1], [-0.15, 0.15], [-1, 1]])
    env = LunarLanderEnv(target=target)
    _, obs, _, info = run(env, [0.0, 1.19, 0.0, 0.0, 0.0, 0.0], [1.0, 0.0])
    assert info["reason"] == "target" and info["success"]
    assert np.all((obs >= target[:, 0]) & (obs <= target[:, 1]))


def test_rgb_array_render() -> None:
    env = LunarLanderEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.array([0.5, 0.8]))
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 4


def test_human_render_does_not_crash_headless() -> None:
    env = LunarLanderEnv(render_mode="human")
    env.reset(seed=0)
    env.step(OFF)
    env.close()
