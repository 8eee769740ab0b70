"""CartPole-v1 (unmodified): the model steps exactly as the environment, its interval
enclosures hold the environment's successors over held frames, and `redax cartpole` at its
default grid balances the pole from the environment's resets; its saved controller flies
through `controllers.load_policy` with Discrete actions."""

from __future__ import annotations

import json
import os

import gymnasium
import numpy as np
import pytest

from controllers import HoldAction, load_policy
from redax.core.interval import Interval
from redax.models.cartpole import (
    C,
    cartpole_box,
    cartpole_pv_box,
    cartpole_step,
    cartpole_vto_box,
    from_pv,
    to_pv,
)
from redax_cli import cartpole

LOW = np.array([-2.4, -2.0, -0.21, -2.5])
HIGH = -LOW


def _env_step(env, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The environment's successors of `states` (N, 4) under `actions` (N,)."""
    inner = env.unwrapped
    out = np.empty_like(states)
    for i, (s, a) in enumerate(zip(states, actions, strict=True)):
        inner.state = np.array(s, dtype=np.float64)
        inner.steps_beyond_terminated = None
        inner.step(int(a))
        out[i] = inner.state
    return out


@pytest.fixture(scope="module")
def env():
    e = gymnasium.make("CartPole-v1")
    e.reset(seed=0)
    yield e
    e.close()


def test_the_model_steps_exactly_as_the_environment(env):
    rng = np.random.default_rng(0)
    s = rng.uniform(LOW, HIGH, (400, 4))
    a = rng.integers(0, 2, 400)
    assert np.array_equal(cartpole_step(s, a[:, None]), _env_step(env, s, a))
    assert np.allclose(from_pv(to_pv(s)), s, rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_the_enclosures_hold_the_environments_successors_over_held_frames(env, seed):
    """Random boxes of (x, x_dot, theta, omega), their corners and random points, held for 1..5
    frames: each frame of the environment lies in the iterated enclosure, in the environment's
    coordinates and in (p, v, theta, omega) and (v, theta, omega)."""
    rng = np.random.default_rng(seed)
    n_boxes, n_points = 40, 40
    corners = np.array(np.meshgrid(*[[0.0, 1.0]] * 4, indexing="ij")).reshape(4, -1).T
    for _ in range(n_boxes):
        width = rng.uniform(0, [0.05, 0.1, 0.01, 0.1])
        lo = rng.uniform(LOW * 0.8, HIGH * 0.8 - width)
        hi = lo + width
        a = int(rng.integers(0, 2))
        frac = np.vstack([corners, rng.uniform(0, 1, (n_points, 4))])
        pts = lo + frac * (hi - lo)
        u = np.full((1, 1), a)
        box = Interval(lo[None], hi[None])
        z = to_pv(pts)
        pv = Interval(z.min(axis=0)[None], z.max(axis=0)[None])  # the box of the points in (p, v)
        vto = pv[:, 1:]
        states = pts
        for _frame in range(5):
            states = _env_step(env, states, np.full(len(states), a))
            box, pv, vto = cartpole_box(box, u), cartpole_pv_box(pv, u), cartpole_vto_box(vto, u)
            assert np.all(box.contains(states)), (lo, hi, a)
            assert np.all(pv.contains(to_pv(states))), (lo, hi, a)
            assert np.all(vto.contains(to_pv(states)[:, 1:])), (lo, hi, a)


def test_the_push_nearly_cancels_from_v():
    """In (v, theta, omega) a push moves v by far less than it moves x_dot (the reason for
    the coordinates): at theta = 0 not at all."""
    s = np.zeros((2, 4))
    nxt = cartpole_step(s, np.array([[0], [1]]))
    assert abs(nxt[1, 1] - nxt[0, 1]) > 0.3
    assert np.allclose(to_pv(nxt)[:, 1], 0.0, atol=1e-15)
    assert C == pytest.approx(2 / 3)


def test_redax_cartpole_balances_from_resets_and_flies_through_load_policy(tmp_path):
    out = str(tmp_path / "out")
    code = cartpole.main(["--out", out, "--no-progress", "--no-figures", "--executor", "serial",
                          "--reset-episodes", "20", "--episodes", "10"])
    assert code == 0
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
    assert s["env_id"] == "CartPole-v1" and s["sound"] is True and s["fixed_point"] is True
    fr, cl = s["from_reset"], s["closed_loop"]
    assert fr["episodes"] == 20 and fr["winning_starts"] == 20 and fr["successes"] == 20
    assert fr["reasons"] == {"truncated": 20}
    assert cl["successes"] == 10
    assert s["guarantee"]["x_bound_from_reset"] < 2.4

    env = HoldAction(gymnasium.make("CartPole-v1"), s["period"])
    policy = load_policy(os.path.join(out, "controller.redax"), obs_map=cartpole.observe,
                         action_space=env.action_space)
    for seed in range(100, 103):
        obs, _ = env.reset(seed=seed)
        frames, terminated, truncated = 0, False, False
        while not (terminated or truncated):
            action = policy(obs)
            assert env.action_space.contains(action) and int(action) in (0, 1)
            assert not policy.last_info["fallback"]
            obs, _, terminated, truncated, info = env.step(action)
            frames += info["frames"]
        assert truncated and not terminated and frames == 500
    env.close()
