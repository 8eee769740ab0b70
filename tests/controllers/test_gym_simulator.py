"""Gymnasium environments as batched simulators, and closed loops on unmodified environments
(real Gymnasium, real CUDD)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from controllers.gym_simulator import GymSimulator
from controllers.gym_tasks import SetStateOnReset, entry_step, stays_inside
from redax import SpaceError
from redax.abstraction.build import abstract
from redax.abstraction.overapprox import Empirical
from redax.abstraction.samplers import Exhaustive
from redax.core.interval import Interval
from redax.models.classic import mountain_car_box, mountain_car_step, pendulum_step
from redax.pipeline.system import Control, Reach, State, build_problem


def _car(**kw) -> GymSimulator:
    return GymSimulator("MountainCar-v0", ["position", "velocity"], [[-1.2, 0.6], [-.07, .07]],
                        ["action"], [[0, 2]], **kw)


def _batch(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-1.2, 0.6, n), rng.uniform(-.07, .07, n)])
    return x, rng.integers(0, 3, (n, 1)).astype(float)


def test_the_environment_steps_as_its_model_and_inside_the_enclosure():
    x, u = _batch(300)
    got = _car().step(x, u, 3)
    want = x
    for _ in range(3):
        want = mountain_car_step(want, u)
    assert np.abs(got - want).max() <= 1e-15
    box = mountain_car_box(Interval(x - 1e-4, x + 1e-4), u)
    one = _car().step(x, u, 1)
    assert np.all((box.lo <= one) & (one <= box.hi))
    pend = GymSimulator("Pendulum-v1", ["theta", "omega"], [[-np.pi, np.pi], [-8, 8]],
                        ["torque"], [[-2, 2]], [True, False])
    th = np.column_stack([np.linspace(-3, 3, 50), np.linspace(-8, 8, 50)])
    tq = np.full((50, 1), 1.5)
    assert np.array_equal(pend.step(th, tq, 1), pendulum_step(th, tq))


def test_a_vector_environment_gives_the_same_successors():
    x, u = _batch(37, seed=1)
    vec = _car(vector=2)
    try:
        assert np.array_equal(vec.step(x, u, 40), _car().step(x, u, 40))  # 40 steps: some end
    finally:
        vec.close()


def test_user_set_and_get_functions_and_unsettable_environments():
    def get(env):
        return np.array(env.unwrapped.state, dtype=float)

    def put(env, x):
        env.unwrapped.state = (float(x[0]), float(x[1]))

    x, u = _batch(20, seed=2)
    assert np.array_equal(_car(get_state=get, set_state=put).step(x, u), _car().step(x, u))
    with pytest.raises(SpaceError, match="FrozenLake-v1 cannot be set.*no attribute 'state'"):
        GymSimulator("FrozenLake-v1", ["s"], [[0, 15]], ["a"], [[0, 3]])


def test_process_pool_sampling_equals_serial_sampling():
    prob = build_problem([State("position", -1.2, 0.6, bits=4),
                          State("velocity", -.07, .07, bits=4)],
                         [Control("action", (0, 1, 2))], Reach({"position": (0.5, 0.6)}))
    spec = prob.specs["F"]
    sim, emp = _car(), Empirical(k=2, axes=2, margin=1e-4)
    a = abstract(prob.mgr, spec, sim, Exhaustive(), emp, executor="serial", chunk_size=64)
    b = abstract(prob.mgr, spec, sim, Exhaustive(), emp, executor="process", chunk_size=64)
    assert a.pred == b.pred and a.count_nb() > 0


def test_set_state_on_reset_passes_check_env_and_starts_where_asked():
    env = SetStateOnReset(gymnasium.make("MountainCar-v0"))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0, options={"state": [0.1, 0.01]})
    assert np.allclose(obs, [0.1, 0.01]) and np.allclose(env.unwrapped.state, [0.1, 0.01])
    obs, _ = env.reset(seed=3)
    assert -0.6 <= obs[0] <= -0.4


def test_stays_inside_needs_the_end_of_the_run_inside():
    traj = np.array([[0.0], [1.0], [0.2], [0.1]])
    inside = stays_inside(lambda t: np.abs(t[:, 0]) < 0.5)
    assert inside(traj, False, True, {}) and entry_step(traj, lambda t: t[:, 0] < 0.5) == 2
    assert not inside(traj, True, False, {}) and not inside(traj[:2], False, True, {})
