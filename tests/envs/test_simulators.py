"""The batched simulators: protocol, equations, input checks, lander physics facts."""

from __future__ import annotations

import gc
import os
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pymunk
import pytest

from envs import (
    DubinsSimulator,
    EnvInputError,
    LanderSimulator,
    Simulator,
    action_to_paper,
    paper_to_action,
)
from envs import lander_physics as lp


@pytest.mark.parametrize("sim", [DubinsSimulator(), LanderSimulator()])
def test_simulators_satisfy_protocol(sim: Simulator) -> None:
    assert isinstance(sim, Simulator)
    d, m = len(sim.state_names), len(sim.control_names)
    assert sim.state_bounds.shape == (d, 2) and sim.control_bounds.shape == (m, 2)
    assert len(sim.periodic) == d
    rng = np.random.default_rng(0)
    x = rng.uniform(sim.state_bounds[:, 0], sim.state_bounds[:, 1], size=(5, d))
    u = rng.uniform(sim.control_bounds[:, 0], sim.control_bounds[:, 1], size=(5, m))
    out = sim.step(x, u)
    assert out.shape == (5, d) and out.dtype == np.float64
    # zero-order hold: equal to repeated single steps up to the rounding of unit conversions
    chained = sim.step(sim.step(sim.step(x, u), u), u)
    assert np.allclose(sim.step(x, u, steps=3), chained, rtol=0, atol=1e-12)


def test_dubins_equations_and_wrap() -> None:
    rng = np.random.default_rng(1)
    sim = DubinsSimulator()
    x = rng.uniform([-2, -2, -np.pi], [2, 2, np.pi], size=(1000, 3))
    u = rng.uniform([0, -1.5], [0.5, 1.5], size=(1000, 2))
    out = sim.step(x, u)
    assert np.allclose(out[:, 0], x[:, 0] + u[:, 0] * np.cos(x[:, 2]), atol=1e-15)
    assert np.allclose(out[:, 1], x[:, 1] + u[:, 0] * np.sin(x[:, 2]), atol=1e-15)
    dtheta = np.angle(np.exp(1j * (out[:, 2] - x[:, 2] - u[:, 0] / 1.4 * np.sin(u[:, 1]))))
    assert np.allclose(dtheta, 0.0, atol=1e-12)
    assert np.all(out[:, 2] >= -np.pi) and np.all(out[:, 2] < np.pi)
    wrapped = sim.step(np.array([[0.0, 0.0, np.pi - 1e-3]]), np.array([[0.5, 1.5]]))
    assert wrapped[0, 2] == pytest.approx(np.pi - 1e-3 + 0.5 / 1.4 * np.sin(1.5) - 2 * np.pi)


def test_dubins_broadcasts_one_control() -> None:
    x = np.zeros((4, 3))
    assert np.array_equal(DubinsSimulator().step(x, np.array([0.5, 0.0]))[:, 0], [0.5] * 4)


@pytest.mark.parametrize(
    ("states", "controls", "steps", "words"),
    [
        (np.zeros((2, 2)), np.zeros((2, 2)), 1, "states"),
        (np.zeros((2, 3)), np.zeros((3, 2)), 1, "controls"),
        (np.array([[0.0, np.nan, 0.0]]), np.zeros((1, 2)), 1, "states"),
        (np.zeros((1, 3)), np.array([[0.6, 0.0]]), 1, "v=0.6"),
        (np.zeros((1, 3)), np.array([[0.5, -2.0]]), 1, "omega=-2.0"),
        (np.zeros((1, 3)), np.zeros((1, 2)), 0, "steps"),
    ],
)
def test_dubins_rejects_bad_input(states, controls, steps, words) -> None:
    with pytest.raises(EnvInputError, match=words):
        DubinsSimulator().step(states, controls, steps)


def test_lander_rejects_bad_controls() -> None:
    sim = LanderSimulator()
    with pytest.raises(EnvInputError, match="main=1.5"):
        sim.step(np.zeros((1, 6)), np.array([[1.5, 0.0]]))
    with pytest.raises(EnvInputError, match="finite"):
        sim.step(np.zeros((1, 6)), np.array([[np.nan, 0.0]]))


def test_lander_free_fall_matches_discrete_gravity() -> None:
    """50 frames from rest: v_n = g dt n, y_n = y_0 + g dt^2 n (n + 1) / 2 (semi-implicit)."""
    n, dt, g = 50, 1.0 / 50, -10.0
    start = np.array([[0.1, 1.0, 0.0, 0.0, 0.0, 0.0]])
    out = LanderSimulator().step(start, np.array([[-1.0, 0.0]]), steps=n)[0]
    drop = g * dt**2 * n * (n + 1) / 2  # -5.1 world units (continuous time: -5)
    assert drop == pytest.approx(-5.1)
    assert out[1] == pytest.approx(1.0 + drop / (lp.H / 2), abs=1e-9)
    assert out[3] == pytest.approx(g * n * dt * (lp.H / 2) / lp.FPS, abs=1e-9)  # -10 m/s
    assert np.allclose(out[[0, 2, 4, 5]], [0.1, 0.0, 0.0, 0.0], atol=1e-12)


def _pymunk_reference(world: np.ndarray, action: np.ndarray) -> np.ndarray:
    """Engine impulses applied with pymunk's own API at Gymnasium's engine positions."""
    body = pymunk.Body(lp.MASS, lp.MOMENT)
    body.position, body.angle = (world[0], world[1]), world[2]
    body.velocity, body.angular_velocity = (world[3], world[4]), world[5]
    tip = np.array([np.sin(world[2]), np.cos(world[2])])
    side = np.array([-tip[1], tip[0]])
    u1, u2 = action_to_paper(action)
    to_body = np.array([[np.cos(world[2]), np.sin(world[2])],
                        [-np.sin(world[2]), np.cos(world[2])]])
    if u1 > 0:
        o = np.array([tip[0] * 4 / 30, -tip[1] * 4 / 30])
        body.apply_impulse_at_local_point(tuple(to_body @ (-o * 13 * u1)), tuple(to_body @ o))
    if u2 != 0:
        o = np.array([side[0], -side[1]]) * np.sign(u2) * 12 / 30
        r = o + np.array([-tip[0] * 17 / 30, tip[1] * 14 / 30])
        body.apply_impulse_at_local_point(tuple(to_body @ (-o * 0.6 * abs(u2))),
                                          tuple(to_body @ r))
    return np.array([body.velocity.x, body.velocity.y + (-10.0 / 50), body.angular_velocity])


@pytest.mark.parametrize("action", [(0.32, 0.0), (1.0, 0.7), (-1.0, -0.9), (0.66, 0.51)])
def test_lander_impulses_match_pymunk_apply_impulse(action) -> None:
    world = np.array([10.0, 8.0, 0.3, 1.0, -2.0, 0.4])
    act = np.array(action)
    got = lp.thrust_and_gravity(world[None, :], act[None, :])[0]
    assert np.allclose(got, _pymunk_reference(world, act), rtol=0, atol=1e-12)


def test_lander_one_frame_is_near_the_paper_model() -> None:
    """At theta = 0 the identified coefficients of the paper hold (hull 34 px, density 5)."""
    x = np.array([[0.0, 0.5, 0.2, -0.1, 0.0, 0.1]] * 2)
    out = LanderSimulator().step(x, paper_to_action([0.0, 1.0], [0.0, 0.0]))
    assert out[0, 3] - x[0, 3] == pytest.approx(-0.0267, abs=1e-4)  # gravity
    assert out[1, 3] - x[1, 3] == pytest.approx(0.0359 - 0.0267, abs=2e-4)  # u1 = 1
    assert out[0, 4] == pytest.approx(0.05 * 0.1, abs=1e-12)
    assert out[0, 0] == pytest.approx(0.01 * 0.2, abs=1e-12)


def test_lander_bodies_do_not_interact() -> None:
    rng = np.random.default_rng(3)
    x = rng.uniform(lp_region()[:, 0], lp_region()[:, 1], size=(20, 6))
    x[5] = x[4]  # identical (fully overlapping) landers
    u = rng.uniform(-1, 1, size=(20, 2))
    together = LanderSimulator().step(x, u, steps=10)
    alone = np.vstack([LanderSimulator().step(x[i:i + 1], u[i:i + 1], steps=10)
                       for i in range(20)])
    assert np.array_equal(together, alone)


def lp_region() -> np.ndarray:
    return LanderSimulator().state_bounds


def test_lander_noise_is_seeded_and_pickling_drops_the_space() -> None:
    x, u = np.zeros((3, 6)), np.full((3, 2), 0.9)
    a = LanderSimulator(engine_noise=1.0, seed=7).step(x, u, steps=5)
    b = LanderSimulator(engine_noise=1.0, seed=7).step(x, u, steps=5)
    assert np.array_equal(a, b)
    assert not np.allclose(a, LanderSimulator().step(x, u, steps=5))
    sim = LanderSimulator()
    first = sim.step(x, u)
    clone = pickle.loads(pickle.dumps(sim))
    assert np.array_equal(clone.step(x, u), first)


def test_paper_controls_round_trip() -> None:
    u1 = np.array([0.0, 0.66, 0.83, 1.0])
    for u2 in (-0.5, 0.0, 0.5):
        act = paper_to_action(u1, np.full(4, u2))
        assert np.all(np.abs(act) <= 1.0)
        got1, got2 = action_to_paper(act)
        assert np.allclose(got1, u1, atol=1e-15) and np.allclose(got2, u2, atol=1e-15)
    assert np.allclose(paper_to_action(0.66, 0.0), [0.32, 0.0])
    with pytest.raises(EnvInputError, match="u1"):
        paper_to_action(0.3, 0.0)
    with pytest.raises(EnvInputError, match="u2"):
        paper_to_action(0.0, 0.2)


def test_lander_reuses_spaces_across_batch_sizes() -> None:
    sim = LanderSimulator()
    rng = np.random.default_rng(4)
    x = rng.uniform(lp_region()[:, 0], lp_region()[:, 1], size=(7, 6))
    u = rng.uniform(-1, 1, size=(7, 2))
    first = sim.step(x, u, steps=4)
    for n in (1, 3, 5, 2, 6, 7):
        assert np.array_equal(sim.step(x[:n], u[:n], steps=4), first[:n])
    assert sim.step(np.zeros((0, 6)), np.zeros((0, 2))).shape == (0, 6)
    assert DubinsSimulator().step(np.zeros((0, 3)), np.zeros((0, 2))).shape == (0, 3)


def test_lander_batch_results_do_not_depend_on_the_batch_size():
    """Batches share pymunk spaces rounded up in size (spare bodies fly unread copies): every
    state's successor is bit-identical whatever batch it travels in."""
    from envs import LanderSimulator

    rng = np.random.default_rng(3)
    sim = LanderSimulator()
    x = rng.uniform(sim.state_bounds[:, 0], sim.state_bounds[:, 1], (37, 6))
    u = rng.uniform(-1, 1, (37, 2))
    whole = sim.step(x, u, 9)
    for lo, hi in ((0, 1), (0, 9), (5, 22), (20, 37)):
        part = LanderSimulator().step(x[lo:hi], u[lo:hi], 9)
        assert np.array_equal(part, whole[lo:hi])


def _resident_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux /proc")
def test_lander_world_reads_do_not_leak_memory() -> None:
    # pymunk never frees a batch Buffer's C arrays: one new Buffer per read grew the process
    # by 48 bytes per body per frame (here 2000 reads of 4096 bodies = 393 MB).
    world = lp.LanderWorld(4096)
    state = world.get_world()
    before = _resident_bytes()
    for _ in range(2000):
        world.set_world(state)
        state = world.get_world()
    assert _resident_bytes() - before < 40 * 2**20


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux /proc")
def test_replaced_lander_worlds_do_not_leak_memory() -> None:
    # A simulator replaces cached worlds as batch sizes change; a read buffer per world
    # leaked 56 bytes per body with each world (here 30 worlds of 8000 bodies = 13 MB).
    lp.LanderWorld(8000).get_world()
    gc.collect()
    before = _resident_bytes()
    for _ in range(30):
        lp.LanderWorld(8000).get_world()
    gc.collect()  # a pymunk space and its bodies form cycles
    assert _resident_bytes() - before < 6 * 2**20


def test_lander_simulator_shared_by_threads_steps_each_batch_alone() -> None:
    # A thread pool hands every task the same simulator: each thread gets its own spaces.
    sim = LanderSimulator()
    rng = np.random.default_rng(3)
    lo, hi = sim.state_bounds[:, 0], sim.state_bounds[:, 1]
    batches = [rng.uniform(lo, hi, size=(2048, 6)) for _ in range(8)]
    u = np.array([0.5, -0.6])
    alone = [LanderSimulator().step(x, u, 5) for x in batches]
    with ThreadPoolExecutor(4) as pool:
        shared = list(pool.map(lambda x: sim.step(x, u, 5), batches))
    for a, b in zip(alone, shared, strict=True):
        np.testing.assert_array_equal(a, b)
