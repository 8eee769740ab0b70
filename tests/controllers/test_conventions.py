"""Gymnasium's conventions: wrappers `check_env` takes from `gymnasium.make`, float32 action
boxes, the environment's declared action map, the fallback route from default resets, the
sampling default of `validate`, and policies and shields that pickle (spawned processes)."""

from __future__ import annotations

import copy
import functools
import multiprocessing
import pickle

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs
from controllers import (
    ControllerPolicy,
    ControllerShield,
    HoldAction,
    sample_winning,
    validate,
    validate_from_reset,
)
from redax import ControllerError
from redax.models.dubins import dubins_action


def _points(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n),
                            rng.uniform(-np.pi, np.pi, n)])


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped")
@pytest.mark.filterwarnings("ignore:.*recommend.*normaliz")
def test_check_env_passes_on_wrappers_of_registered_envs(dubins):
    c = dubins.controller
    env = gymnasium.make("redax/Dubins-v0", physical_actions=True)
    check_env(ControllerShield(env, c, action_map=dubins_action), skip_render_check=True)
    check_env(HoldAction(gymnasium.make("redax/Dubins-v0"), 3), skip_render_check=True)
    shielded = ControllerShield(HoldAction(gymnasium.make("redax/Dubins-v0"), 2),
                                ControllerPolicy.for_env(c, gymnasium.make("redax/Dubins-v0")))
    check_env(shielded, skip_render_check=True)
    names = [w.name for w in shielded.spec.additional_wrappers]
    assert names == ["HoldAction", "ControllerShield"]
    assert shielded.spec.additional_wrappers[0].kwargs == {"period": 2}


def test_action_boxes_are_float32_and_dynamics_float64():
    for kwargs in ({}, {"physical_actions": True}):
        env = gymnasium.make("redax/Dubins-v0", **kwargs)
        assert env.action_space.dtype == np.float32
        obs, _ = env.reset(seed=0)
        assert obs.dtype == np.float64 == env.observation_space.dtype
        after, *_ = env.step(env.action_space.sample())
        assert after.dtype == np.float64


def test_the_policy_maps_controls_into_the_declared_action_space(dubins):
    c = dubins.controller
    env = gymnasium.make("redax/Dubins-v0")  # normalized actions
    with pytest.raises(ControllerError, match="ControllerPolicy.for_env"):
        ControllerPolicy(c, action_space=env.action_space)
    policy = ControllerPolicy.for_env(c, env)
    physical = ControllerPolicy(c, action_map=dubins_action)
    for u, a, b in zip(policy.inputs, policy.actions, physical.actions, strict=True):
        assert env.action_space.contains(a) and a.dtype == np.float32
        np.testing.assert_array_equal(envs.DubinsEnv.action_to_control(a), b)
        assert b.tolist() == [u["v"], u["omega"]]
    report = validate(env, policy, episodes=30, seed=1, max_steps=dubins.result.steps + 1)
    assert report.successes == 30 and report.all_met_spec


def test_sample_winning_defaults_to_the_starts_validate_uses(dubins):
    c = dubins.controller
    starts = sample_winning(c, 300, rng=4)
    assert min(c.level_point(s) for s in starts) >= 1  # no target cell
    policy = ControllerPolicy(c, action_map=dubins_action)  # on_outside="raise"
    env = gymnasium.make("redax/Dubins-v0", physical_actions=True)
    report = validate(env, policy, initial_states=starts, max_steps=dubins.result.steps + 1)
    assert report.successes == 300 and not any(r and r.startswith("policy")
                                               for r in report.reasons)
    assert validate(env, policy, episodes=50, seed=4).initial_states.tolist() == \
        sample_winning(c, 50, rng=np.random.default_rng(4)).tolist()


def test_the_fallback_route_from_default_resets(dubins):
    """`evaluate_policy`-style use from `env.reset()`: "raise" raises on the first start
    outside the winning set; "fallback" flies every episode to its end, flagged."""
    c = dubins.controller
    env = gymnasium.make("redax/Dubins-v0")
    strict = ControllerPolicy.for_env(c, env)
    starts = [env.reset(seed=i)[0] for i in range(40)]
    outside = [o for o in starts if not strict.is_winning(o)]
    assert outside, "the default resets all start in the winning set"
    with pytest.raises(ControllerError, match="not winning"):
        strict.predict(outside[0])
    idle = env.unwrapped.action_of_controls({"v": 0.25, "omega": 0.0})
    policy = ControllerPolicy.for_env(c, env, on_outside="fallback", fallback_action=idle)
    returns = []
    for i in range(40):
        obs, _ = env.reset(seed=i)
        done, total = False, 0.0
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, reward, term, trunc, _ = env.step(action)
            total, done = total + reward, term or trunc
        returns.append(total)
    assert len(returns) == 40
    report = validate_from_reset(env, policy, episodes=40, seed=0)
    winning = np.asarray(report.started_winning)
    assert winning.sum() == 40 - len(outside)
    assert all(report.reasons[k] == "target" for k in np.flatnonzero(winning))


def _decisions(policy: ControllerPolicy, points: np.ndarray) -> tuple:
    actions, info = policy.decide_batch(points)
    return actions, info["level"], info["fallback"]


@pytest.mark.parametrize("max_cells", [4_000_000, 1000], ids=["dense", "bdd"])
def test_policies_pickle_without_the_manager(dubins, max_cells):
    c = dubins.controller
    policy = ControllerPolicy(c, action_map=dubins_action, max_cells=max_cells,
                              on_outside="fallback", fallback_action=[0.25, 0.0])
    points = _points(10_000 if policy.dense else 500, seed=2)
    copy = pickle.loads(pickle.dumps(policy))
    assert (copy.controller is None) == policy.dense
    for a, b in zip(_decisions(policy, points), _decisions(copy, points), strict=True):
        np.testing.assert_array_equal(a, b)
    if not policy.dense:
        assert copy.controller.mgr is not c.mgr
        assert copy.controller.winning_set.count() == c.winning_set.count()


def test_a_bdd_policy_saves_its_controller_once_for_all_its_pickles(dubins, monkeypatch):
    """The bundle a pickle carries is made by the policy's first pickle and reused by later
    pickles and by the copies' own pickles (the controller never changes); every copy decides
    as the policy does."""
    import controllers.policy as policy_module

    saved = []
    real = policy_module._bundle_of
    monkeypatch.setattr(policy_module, "_bundle_of", lambda c: saved.append(c) or real(c))
    policy = ControllerPolicy(dubins.controller, action_map=dubins_action, max_cells=1000,
                              on_outside="fallback", fallback_action=[0.25, 0.0])
    assert not policy.dense
    first = pickle.loads(pickle.dumps(policy))
    second = pickle.loads(pickle.dumps(policy))
    third = pickle.loads(pickle.dumps(first))
    assert saved == [dubins.controller]
    points = _points(300, seed=4)
    for c in (first, second, third):
        assert c.controller is not None and c.controller.mgr is not dubins.controller.mgr
        for a, b in zip(_decisions(policy, points), _decisions(c, points), strict=True):
            np.testing.assert_array_equal(a, b)


def test_deep_copies_share_the_controller_and_own_their_generator(dubins):
    policy = ControllerPolicy(dubins.controller, action_map=dubins_action, choice="random",
                              seed=5, on_outside="fallback", fallback_action=[0.25, 0.0])
    twin = copy.deepcopy(policy)
    assert twin.controller is policy.controller and twin.actions is policy.actions
    points = _points(1000, seed=6)
    np.testing.assert_array_equal(twin.decide_batch(points)[0], policy.decide_batch(points)[0])
    twin.decide_batch(points)
    assert twin.rng.bit_generator.state != policy.rng.bit_generator.state


def test_a_policy_decides_the_same_in_a_spawned_process(dubins):
    policy = ControllerPolicy(dubins.controller, action_map=dubins_action,
                              on_outside="fallback", fallback_action=[0.25, 0.0])
    points = _points(2000, seed=3)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        actions, info = pool.apply(policy.decide_batch, (points,))
    np.testing.assert_array_equal(actions, policy.decide_batch(points)[0])
    np.testing.assert_array_equal(info["level"], policy.decide_batch(points)[1]["level"])


def _shielded_env(policy: ControllerPolicy) -> gymnasium.Env:
    return ControllerShield(gymnasium.make("redax/Dubins-v0"), policy)


def test_shields_run_in_spawned_vector_envs(dubins):
    policy = ControllerPolicy.for_env(dubins.controller, gymnasium.make("redax/Dubins-v0"))
    shield = _shielded_env(policy)
    shield.reset(seed=0)
    copy = pickle.loads(pickle.dumps(shield))
    assert copy.policy.actions.tolist() == policy.actions.tolist()
    vec = gymnasium.vector.AsyncVectorEnv([functools.partial(_shielded_env, policy)] * 2,
                                          context="spawn")
    try:
        vec.reset(seed=0)
        for _ in range(5):
            _, _, _, _, info = vec.step(vec.action_space.sample())
            assert "shield" in info
    finally:
        vec.close()


def test_controller_repr_says_what_it_is(dubins):
    text = repr(dubins.controller)
    assert text.startswith("MemorylessController(kind='reach', grid=px:128 x py:128 x theta:128")
    won = dubins.controller.winning_set.count()
    assert f"winning={won:,} of 2,097,152 cells" in text and "(6 inputs)" in text
