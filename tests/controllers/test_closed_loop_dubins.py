"""Closed loop on the real Dubins environment with the sound controller: every run from the
winning set reaches the target within the level of its start (<= the game's steps), inside the
domain, with physical and with normalized actions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs
from controllers import ControllerPolicy, plot_validation, sample_winning, validate


def _check_report(report, controller, steps: int, episodes: int) -> None:
    assert report.episodes == episodes
    assert report.failures == [], [(f.reason, f.trajectory.tolist()) for f in report.failures]
    assert report.successes == episodes and report.success_rate == 1.0
    assert report.all_met_spec
    assert bool(report.started_winning.all())
    assert (report.initial_levels >= 1).all() and (report.initial_levels <= steps).all()
    # a level-k start needs at most k steps: the level drops by at least one per step
    assert all(1 <= s <= lv for s, lv in zip(report.steps, report.initial_levels, strict=True))
    assert report.steps_to_target == report.steps
    for traj in report.trajectories:
        assert np.all(np.abs(traj[:, :2]) <= 2.0)
        assert np.all(np.abs(traj[-1, :2]) <= 0.4)  # ended in the environment's target
        assert all(controller.is_winning_point(p) for p in traj[:-1])


def test_sound_dubins_reaches_target_from_every_sampled_state(dubins, dubins_policy, tmp_path):
    problem, result = dubins.problem, dubins.result
    env = gym.make(problem.env_id, **problem.env_kwargs)
    report = validate(env, dubins_policy, episodes=250, max_steps=result.steps, seed=11)
    _check_report(report, dubins.controller, result.steps, 250)
    assert 1.0 <= report.mean_steps_to_target <= result.steps
    assert "250/250" in report.summary()
    png = tmp_path / "dubins.png"
    plot_validation(report, dubins.controller, "px", "py", path=str(png))
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"


def test_normalized_actions_and_random_choice(dubins):
    """The default environment takes normalized actions (v / 0.5, omega / 1.5)."""
    env = envs.DubinsEnv()
    policy = ControllerPolicy(dubins.controller,
                              action_map=lambda u: envs.DubinsEnv.control_to_action(
                                  np.array([u["v"], u["omega"]])),
                              choice="random", seed=3, action_space=env.action_space)
    starts = sample_winning(dubins.controller, 60, rng=5, min_level=1)
    report = validate(env, policy, initial_states=starts, max_steps=dubins.result.steps)
    _check_report(report, dubins.controller, dubins.result.steps, 60)
    np.testing.assert_array_equal(report.initial_states, starts)


def test_sample_winning_is_uniform_over_winning_cells(dubins):
    c = dubins.controller
    pts = sample_winning(c, 400, rng=0, min_level=0)
    assert all(c.is_winning_point(p) for p in pts)
    levels = np.array([c.level_point(p) for p in pts])
    table = c.level_table()
    share = np.bincount(table[table >= 0], minlength=len(c.levels)) / np.sum(table >= 0)
    observed = np.bincount(levels, minlength=len(c.levels)) / len(levels)
    # 400 draws: each level's share within 4 standard errors of its share of winning cells
    se = np.sqrt(share * (1 - share) / len(levels))
    assert np.all(np.abs(observed - share) <= 4 * se + 1e-12)
    high = sample_winning(c, 50, rng=1, min_level=3)
    assert min(c.level_point(p) for p in high) >= 3


def test_failures_are_reported_with_reasons_and_trajectories(dubins, dubins_policy):
    """A policy that ignores the controller fails from winning starts (all_met_spec is False);
    runs from losing starts fail without breaking the specification claim."""
    problem, c = dubins.problem, dubins.controller
    env = gym.make(problem.env_id, **problem.env_kwargs)
    starts = sample_winning(c, 20, rng=3, min_level=1)

    def straight(obs):
        return np.array([0.5, 0.0])

    report = validate(env, straight, initial_states=starts, max_steps=20, winning=c)
    assert report.failures and not report.all_met_spec
    assert report.successes + len(report.failures) == 20
    for f in report.failures:  # driving straight on: out of the domain, unless through the target
        assert f.reason == "out_of_domain"
        np.testing.assert_array_equal(f.initial_state, starts[f.episode])
        np.testing.assert_allclose(f.trajectory[0], starts[f.episode], atol=1e-12)
        assert f.started_winning and f.initial_level >= 1
        assert np.abs(f.trajectory[-1, :2]).max() > 2.0
        assert len(f.actions) == len(f.trajectory) - 1
    with pytest.raises(Exception, match="initial_states or a controller"):
        validate(env, straight, episodes=3)

    losing = np.array([[1.95, 0.0, 0.0]])
    assert not c.is_winning_point(losing[0])
    report = validate(env, dubins_policy, initial_states=losing, max_steps=20)
    assert report.successes == 0 and report.all_met_spec is None  # it did not start in W
    assert report.failures[0].reason.startswith("policy: ") and "not winning" in \
        report.failures[0].reason
    assert not report.failures[0].started_winning and report.failures[0].initial_level == -1
    fb = ControllerPolicy(c, action_map=problem.action_of, on_outside="fallback",
                          fallback_action=[0.5, 0.0])
    report = validate(env, fb, initial_states=losing, max_steps=20)
    assert report.failures[0].reason == "policy: fallback (not_winning)"
    assert len(report.failures[0].trajectory) == 2  # one step, then out of the domain
