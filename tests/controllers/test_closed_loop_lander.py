"""Closed loop on the pymunk lunar lander with a reduced-grid controller (the "tiny" preset,
empirical abstraction, 9-frame zero-order hold): at least 95% of runs from the winning set reach
the target; every failure comes with its reason and full frame-by-frame trajectory."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs
from controllers import ControllerPolicy, HoldAction, sample_winning, validate
from redax import ControllerError
from redax.lander import lander_empirical, lander_problem
from redax.pipeline import abstract_problem, synthesize
from redax.samplers import ShiftedGrids

# A descent box above the pad: high enough that no foot touches the ground in it (the
# abstraction omits the ground, the environment does not), wide enough for the small grid.
TARGET = {"px": (-0.4, 0.4), "py": (0.15, 0.6), "vy": (-0.6, 0.4)}


@pytest.fixture(scope="module")
def lander():
    problem = lander_problem(envs.paper_to_action, preset="tiny", target=TARGET)
    comps = abstract_problem(problem, envs.LanderSimulator(), ShiftedGrids(), lander_empirical(),
                             executor="serial")
    result = synthesize(problem, comps)
    assert result.controller is not None
    return problem, result


def _check(report, episodes: int, period: int) -> None:
    assert report.episodes == episodes
    assert report.success_rate >= 0.95, report.summary()
    assert report.successes + len(report.failures) == episodes
    for f in report.failures:  # reported, not hidden: reason, start and every frame
        assert f.reason and f.started_winning
        np.testing.assert_allclose(f.trajectory[0], f.initial_state, atol=1e-12)
        assert len(f.trajectory) >= 2 and f.trajectory.shape[1] == 6
        assert len(f.actions) >= 1
    for traj, steps in zip(report.trajectories, report.steps, strict=True):
        assert steps <= len(traj) - 1 <= steps * period  # frames of the held actions


def test_lander_reaches_target_from_the_winning_set(lander):
    problem, result = lander
    c = result.controller
    assert len(c.levels) >= 4  # the winning set is more than the target and its neighbours
    env = HoldAction(gym.make(problem.env_id, **problem.env_kwargs), problem.period)
    policy = ControllerPolicy(c, action_map=problem.action_of, action_space=env.action_space)
    assert not policy.dense  # 2^25 cells: BDD lookups, cached per cell
    report = validate(env, policy, episodes=100, max_steps=result.steps + 2, seed=0)
    _check(report, 100, problem.period)
    print("lander, uniform over W \\ T:", report.summary())
    # runs from deeper basins take several controller steps
    deep = sample_winning(c, 30, rng=1, min_level=3)
    report = validate(env, policy, initial_states=deep, max_steps=result.steps + 2, seed=1)
    _check(report, 30, problem.period)
    assert (report.initial_levels >= 3).all()
    assert max(report.steps_to_target) >= 2
    print("lander, levels >= 3:", report.summary())


def test_hold_action_repeats_and_stops_early():
    env = envs.DubinsEnv(physical_actions=True)
    held = HoldAction(envs.DubinsEnv(physical_actions=True), 3)
    start = np.array([-1.5, -1.5, 0.0])
    env.reset(options={"state": start})
    held.reset(options={"state": start})
    obs3, r3, *_, info = held.step(np.array([0.5, 0.0]))
    frames = [env.step(np.array([0.5, 0.0]))[0] for _ in range(3)]
    np.testing.assert_allclose(obs3, frames[-1])
    np.testing.assert_allclose(info["frame_observations"], np.stack(frames))
    assert info["frames"] == 3 and r3 == -3.0
    held.reset(options={"state": np.array([1.8, 0.0, 0.0])})
    _, _, term, _, info = held.step(np.array([0.5, 0.0]))  # leaves the domain on frame 1
    assert term and info["frames"] == 1 and info["reason"] == "out_of_domain"
    with pytest.raises(ControllerError, match="period"):
        HoldAction(env, 0)
