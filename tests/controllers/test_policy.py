"""ControllerPolicy: quantization agrees with the controller, every decision is an allowed input,
batches equal single decisions, SB3 `predict`, vector envs, the BDD path, choices, errors and
the fallback flag."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import envs
from controllers import ControllerPolicy, sample_winning
from redax import ControllerError, EmbeddedGrid, Manager, MemorylessController, OutOfDomainError
from tests.strategies import covers, probes

PHYS = {"physical_actions": True}


def _flat(controller, point) -> int:
    return int(np.ravel_multi_index(controller.cell(point), controller.shape))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-20, 20)),
                min_size=1, max_size=20))
def test_quantization_matches_the_controller(dubins_policy, points):
    c = dubins_policy.controller
    obs = np.array(points)
    flat, inside = dubins_policy.cells(obs)
    assert inside.all()
    expected = [_flat(c, p) for p in obs]
    assert flat.tolist() == expected
    assert [dubins_policy._cell_scalar(o) for o in obs] == expected


def test_quantization_on_cell_borders_and_the_wrap(dubins_policy):
    c = dubins_policy.controller
    edges = np.linspace(-2, 2, 129)
    th = np.array([-np.pi, np.pi, np.nextafter(-np.pi, -4), 3 * np.pi, -3 * np.pi, 1e-17])
    obs = np.stack([edges[:6], edges[-6:], th], axis=1)
    flat, inside = dubins_policy.cells(obs)
    assert inside.all()
    assert flat.tolist() == [_flat(c, p) for p in obs]
    assert [dubins_policy._cell_scalar(o) for o in obs] == flat.tolist()
    # theta = pi is theta = -pi: the first cell; just below -pi wraps into the last one
    assert c.cell([0.0, 0.0, np.pi])[2] == c.cell([0.0, 0.0, -np.pi])[2] == 0
    assert dubins_policy.cell_tuple(int(flat[2]))[2] == 127


def _everywhere_controller(space, bits: int) -> MemorylessController:
    """A controller over one state `x` on `space` that wins everywhere with one input."""
    mgr = Manager()
    u = EmbeddedGrid(1, 0.0, 0.0)
    mgr.register("x", space)
    mgr.register("u", u)
    mgr.ensure_bits("x", bits)
    valid = space.space_bdd(mgr, "x", bits)
    return MemorylessController(mgr, {"x": space}, {"u": u}, {"x": bits, "u": 0}, valid, [valid])


@settings(max_examples=80, deadline=None)
@given(covers(max_bits=16), st.integers(0, 2**32 - 1), st.booleans())
def test_policy_and_abstraction_quantize_every_face_and_its_neighbours_alike(cover, seed, dense
                                                                             ) -> None:
    # Soundness needs the policy to put a point in the cell the abstraction put it in: on
    # every face, on its np.nextafter neighbours, outside the domain and beyond a period.
    space, bits = cover
    policy = ControllerPolicy(_everywhere_controller(space, bits),
                              max_cells=(1 << bits) if dense else 0)
    pts = probes(space, bits, seed)
    if space.periodic:
        pts = np.concatenate([pts, pts + space.period, pts - 3 * space.period])
    else:
        pts = np.concatenate([pts, np.nextafter([space.lb, space.ub], [-np.inf, np.inf])])
    pts = np.concatenate([pts, [np.nan, np.inf]])
    flat, inside = policy.cells(pts[:, None])
    assert np.array_equal(inside, space.contains(pts))
    assert np.array_equal(flat[inside], space.index(pts[inside], bits))
    assert [policy._cell_scalar(np.array([v])) for v in pts] == np.where(inside, flat, -1).tolist()
    for v, i in zip(pts[inside][::7], flat[inside][::7], strict=True):
        # the abstraction's own rule: the half-open cells that hold the point box [v, v]
        w = float(space._wrap(np.float64(v))) if space.periodic else float(v)
        held = space.index_ranges((w, w), bits, inner=False, clip=False, name="x")
        assert any(lo <= i <= hi for lo, hi in held), (v, i, held)


def test_decisions_are_allowed_inputs_with_the_right_level(dubins, dubins_policy):
    c = dubins.controller
    for p in sample_winning(c, 200, rng=2):
        action, info = dubins_policy.decide(p)
        assert info["fallback"] is False and info["reason"] is None
        assert info["level"] == c.level_point(p)
        assert info["cell"] == c.cell(p)
        assert info["input"] in c.allowed_inputs_point(p)
        np.testing.assert_array_equal(action, [info["input"]["v"], info["input"]["omega"]])
        assert dubins_policy.last_info is info


def test_batch_equals_single_and_predict(dubins, dubins_policy):
    obs = sample_winning(dubins.controller, 64, rng=4)
    batch = dubins_policy(obs)
    assert batch.shape == (64, 2)
    np.testing.assert_array_equal(batch, np.stack([dubins_policy(o) for o in obs]))
    actions, state = dubins_policy.predict(obs, state=None, episode_start=np.ones(64, bool),
                                           deterministic=True)
    np.testing.assert_array_equal(actions, batch)
    assert state is None
    one, st_ = dubins_policy.predict(obs[0], state=("kept",))
    assert one.shape == (2,) and st_ == ("kept",)
    np.testing.assert_array_equal(one, batch[0])
    _, info = dubins_policy.decide_batch(obs)
    assert not info["fallback"].any() and (info["level"] >= 0).all()
    assert dubins_policy.is_winning(obs).all() and dubins_policy.is_winning(obs[0])


def test_inside_sync_vector_env(dubins, dubins_policy):
    c, n = dubins.controller, 4

    def start(rng):
        return sample_winning(c, 1, rng=rng, min_level=1)[0]

    vec = gym.vector.SyncVectorEnv([lambda: envs.DubinsEnv(initial_state=start, **PHYS)
                                    for _ in range(n)])
    obs, _ = vec.reset(seed=7)
    first_end = [None] * n
    for _ in range(dubins.result.steps):
        obs, _, term, trunc, info = vec.step(dubins_policy(obs))
        for i in range(n):
            if (term[i] or trunc[i]) and first_end[i] is None:
                first_end[i] = (bool(info["success"][i]), info["reason"][i])
        if all(e is not None for e in first_end):
            break
    vec.close()
    assert first_end == [(True, "target")] * n


def test_bdd_lookup_equals_dense_lookup(dubins, dubins_policy):
    bdd = ControllerPolicy(dubins.controller, action_map=dubins.problem.action_of, max_cells=0)
    assert not bdd.dense and dubins_policy.dense
    obs = np.concatenate([sample_winning(dubins.controller, 40, rng=9),
                          np.random.default_rng(0).uniform(-2, 2, (40, 3))])
    for o in obs:
        assert dubins_policy.is_winning(o) == bdd.is_winning(o)
        np.testing.assert_array_equal(dubins_policy.allowed_indices(o), bdd.allowed_indices(o))
    win = obs[:40]
    np.testing.assert_array_equal(bdd(win), dubins_policy(win))
    assert len(bdd._cache) > 0


def test_random_and_callable_choices(dubins):
    c = dubins.controller
    obs = sample_winning(c, 100, rng=12, min_level=1)
    a = ControllerPolicy(c, choice="random", seed=5)
    b = ControllerPolicy(c, choice="random", seed=5)
    np.testing.assert_array_equal(a(obs), b(obs))
    picked = set()
    for o in obs:
        _, info = a.decide(o)
        assert info["input"] in c.allowed_inputs_point(o)
        picked.add(tuple(info["input"].values()))
    assert len(picked) >= 3
    last = ControllerPolicy(c, choice=lambda o, cands: len(cands) - 1)
    for o in obs[:20]:
        assert last.decide(o)[1]["input"] == c.allowed_inputs_point(o)[-1]
    np.testing.assert_array_equal(last(obs[:20]), np.stack([last(o) for o in obs[:20]]))
    as_dict = ControllerPolicy(c, choice=lambda o, cands: cands[0])
    assert as_dict.decide(obs[0])[1]["input"] == c.allowed_inputs_point(obs[0])[0]
    bad = ControllerPolicy(c, choice=lambda o, cands: 99)
    with pytest.raises(ControllerError, match="index 99"):
        bad(obs[0])
    foreign = ControllerPolicy(c, choice=lambda o, cands: {"v": 7.0, "omega": 0.0})
    with pytest.raises(ControllerError, match="not one of the allowed"):
        foreign(obs[0])


def _not_winning(controller) -> np.ndarray:
    for p in np.random.default_rng(1).uniform(-2, 2, (1000, 3)):
        if not controller.is_winning_point(p):
            return p
    raise AssertionError("no losing state found")


def test_errors_outside_and_fallback_flag(dubins, dubins_policy):
    c = dubins.controller
    losing = _not_winning(c)
    with pytest.raises(OutOfDomainError, match="outside the controller's state spaces"):
        dubins_policy([2.3, 0.0, 0.0])
    with pytest.raises(OutOfDomainError):
        dubins_policy([np.nan, 0.0, 0.0])
    with pytest.raises(ControllerError, match="not winning"):
        dubins_policy(losing)
    with pytest.raises(ControllerError, match="not winning"):
        dubins_policy(np.stack([sample_winning(c, 1, rng=0)[0], losing]))
    fb = ControllerPolicy(c, on_outside="fallback", fallback_action=[0.25, 0.0])
    action, info = fb.decide([2.3, 0.0, 0.0])
    np.testing.assert_array_equal(action, [0.25, 0.0])
    assert info["fallback"] is True and info["reason"] == "out_of_domain"
    assert fb.last_info["fallback"] is True
    _, info = fb.decide(losing)
    assert info["reason"] == "not_winning" and info["level"] == -1
    win = sample_winning(c, 1, rng=3)[0]
    acts, info = fb.decide_batch(np.stack([win, losing, [0.0, -2.6, 1.0]]))
    assert info["fallback"].tolist() == [False, True, True]
    assert info["reason"] == [None, "not_winning", "out_of_domain"]
    np.testing.assert_array_equal(acts[1:], [[0.25, 0.0], [0.25, 0.0]])
    assert not fb.decide(win)[1]["fallback"]
    by_fn = ControllerPolicy(c, on_outside="fallback", fallback_action=lambda o: -o[:2])
    np.testing.assert_array_equal(by_fn([2.5, 1.0, 0.0]), [-2.5, -1.0])


def test_maps_and_configuration_errors(dubins, dubins_policy):
    c = dubins.controller
    obs = sample_winning(c, 10, rng=6)
    rev = obs[:, ::-1]  # an environment listing (theta, py, px)
    for omap in ({"px": 2, "py": 1, "theta": 0}, [2, 1, 0], lambda o: o[:, ::-1]):
        p = ControllerPolicy(c, obs_map=omap)
        np.testing.assert_array_equal(p(rev), dubins_policy(obs))
    with pytest.raises(ControllerError, match="obs_map"):
        ControllerPolicy(c)(np.zeros(5))
    with pytest.raises(ControllerError, match="misses"):
        ControllerPolicy(c, obs_map={"px": 0})
    with pytest.raises(ControllerError, match="not in the action space"):
        ControllerPolicy(c, action_map=lambda u: [u["v"], u["omega"]],
                         action_space=envs.DubinsEnv().action_space)  # normalized space
    with pytest.raises(ControllerError, match="fallback_action"):
        ControllerPolicy(c, on_outside="fallback")
    with pytest.raises(ControllerError, match="choice"):
        ControllerPolicy(c, choice="best")
    assert "lookup='dense'" in repr(dubins_policy)


def test_actions_come_in_the_action_space_dtype(dubins):
    space = gym.spaces.Box(np.float32([0.0, -1.5]), np.float32([0.5, 1.5]), dtype=np.float32)
    p = ControllerPolicy(dubins.controller, action_map=dubins.problem.action_of,
                         action_space=space, on_outside="fallback", fallback_action=[0.25, 0])
    obs = sample_winning(dubins.controller, 5, rng=0)
    assert p(obs[0]).dtype == np.float32 and p(obs).dtype == np.float32
    assert p([9.0, 0.0, 0.0]).dtype == np.float32
    assert all(space.contains(a) for a in p(obs))
