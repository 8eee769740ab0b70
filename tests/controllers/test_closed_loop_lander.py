"""Closed loop on the pymunk lunar lander with the "tiny" landing controller (sound interval
abstraction of the identified free-flight model, 9-frame zero-order hold): from the
environment's own reset() distribution of that preset, at least 97% of the flights land (on the
pad, at rest); from random winning states, at least 97% land. Every failure comes with its
reason and full frame-by-frame trajectory, and the failure message shows them."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs
from controllers import ControllerPolicy, HoldAction, validate, validate_from_reset
from redax import ControllerError
from redax.abstraction.samplers import Exhaustive
from redax.models.lander import lander_model, lander_problem, lander_sound
from redax.pipeline.stages import abstract_problem, synthesize


@pytest.fixture(scope="module")
def lander():
    problem = lander_problem(envs.paper_to_action, preset="tiny")
    comps = abstract_problem(problem, lander_model(), Exhaustive(), lander_sound(),
                             executor="serial", chunk_size=16384)
    result = synthesize(problem, comps)
    assert result.fixed_point and result.controller is not None
    env = HoldAction(gym.make(problem.env_id, **problem.env_kwargs), problem.period)
    policy = ControllerPolicy(result.controller, action_map=problem.action_of,
                              action_space=env.action_space, on_outside="fallback",
                              fallback_action=problem.action_of(problem.idle))
    return problem, result, env, policy


def _failures(report) -> str:
    lines = [report.summary()]
    for f in report.failures[:5]:
        lines.append(f"episode {f.episode}: {f.reason}, start {np.round(f.initial_state, 4)}"
                     f" (level {f.initial_level}), frames:\n{np.round(f.trajectory, 4)}")
    return "\n".join(lines)


def _check(report, episodes: int, period: int) -> None:
    assert report.episodes == episodes
    assert report.success_rate >= 0.97, _failures(report)
    assert report.successes + len(report.failures) == episodes
    for f in report.failures:  # reported, not hidden: reason, start and every frame
        assert f.reason
        np.testing.assert_allclose(f.trajectory[0], f.initial_state, atol=1e-12)
        assert len(f.trajectory) >= 2 and f.trajectory.shape[1] == 6
    for traj, steps in zip(report.trajectories, report.steps, strict=True):
        assert steps <= len(traj) - 1 <= steps * period  # frames of the held actions


def test_lander_lands_from_the_environments_own_resets(lander):
    problem, result, env, policy = lander
    report = validate_from_reset(env, policy, episodes=150, seed=0)
    _check(report, 150, problem.period)
    assert report.started_winning.mean() >= 0.8, report.started_winning.mean()
    assert {r for r in report.reasons} <= {"landed", "hard_landing", "outside_pad",
                                            "hull_contact", "out_of_bounds", "truncated"}
    assert report.reasons.count("landed") == report.successes
    print("lander from env.reset():", report.summary())


def test_lander_lands_from_the_winning_set(lander):
    problem, result, env, policy = lander
    c = result.controller
    assert len(c.levels) >= 4  # the winning set is more than the target and its neighbours
    assert not policy.dense  # 2^32 cells: BDD lookups, cached per cell
    report = validate(env, policy, episodes=100, seed=0,
                      reached=lambda info: bool(info.get("touched")))
    _check(report, 100, problem.period)
    print("lander, uniform over W \\ T:", report.summary())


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
