"""Both environments under Gymnasium's synchronous and asynchronous vector environments."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)

CASES = [("redax/Dubins-v0", 3), ("redax/LunarLander-v0", 6)]


@pytest.mark.parametrize(("env_id", "dim"), CASES)
def test_sync_vector_env_rollout(env_id: str, dim: int) -> None:
    vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="sync")
    assert isinstance(vec, gym.vector.SyncVectorEnv)
    obs, _ = vec.reset(seed=11)
    assert obs.shape == (3, dim)
    vec.action_space.seed(11)
    finished = 0
    for _ in range(60):
        obs, reward, terminated, truncated, info = vec.step(vec.action_space.sample())
        assert obs.shape == (3, dim) and reward.shape == (3,)
        assert np.all(np.isfinite(obs))
        finished += int(np.sum(terminated | truncated))
        assert "reason" in info and "success" in info
    vec.close()
    if env_id == "redax/Dubins-v0":
        assert finished > 0  # random driving leaves the domain or hits the target


@pytest.mark.parametrize(("env_id", "dim"), CASES)
def test_async_vector_env_matches_sync(env_id: str, dim: int) -> None:
    actions = np.random.default_rng(2).uniform(-1.0, 1.0, size=(15, 2, 2))
    if env_id == "redax/Dubins-v0":
        actions[..., 0] = np.abs(actions[..., 0])
    results = {}
    for mode in ("sync", "async"):
        vec = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
        obs, _ = vec.reset(seed=[1, 2])
        seq = [obs]
        for action in actions:
            obs, *_ = vec.step(action)
            seq.append(obs)
        vec.close()
        results[mode] = np.array(seq)
    assert results["async"].shape == (16, 2, dim)
    assert np.array_equal(results["async"], results["sync"])


def test_direct_async_vector_env_with_options() -> None:
    fns = [lambda: gym.make("redax/Dubins-v0", obstacles=[((1.0, 1.5), (1.0, 1.5))])] * 2
    vec = gym.vector.AsyncVectorEnv(fns)
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (2, 3)
    obs, *_ = vec.step(np.array([[1.0, 0.0], [0.5, 0.5]]))
    assert obs.shape == (2, 3)
    vec.close()
