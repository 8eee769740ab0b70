"""Controllers with memory on the real redax/Dubins-v0: a sequence A then B around an obstacle,
6 bits. The memory travels in SB3's `state` and resets at `episode_start`, the closed loop
visits the regions in order, the shield tracks the memory, and a saved controller decides the
same after loading."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import envs
from controllers import AutomatonPolicy, ControllerShield, run_automaton, sample_winning
from redax import (
    Manager,
    PersistError,
    declare_automaton,
    load_automaton_controller,
    load_controller,
    obstacle,
    save_automaton_controller,
    sequence,
    solve,
)
from redax.abstraction.samplers import Exhaustive
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, predecessor

OBSTACLE = ((-0.2, 0.2), (-0.2, 0.2))


@pytest.fixture(scope="module")
def seq():
    aut = sequence(["A", "B"], avoid="O")
    mgr = Manager()
    declare_automaton(mgr, aut)
    problem = dubins_problem(6, mgr=mgr)
    comps = abstract_problem(problem, envs.DubinsSimulator(), Exhaustive(), dubins_sound(),
                             executor="serial")
    labels = {"A": {"px": (-1.6, -0.6), "py": (-1.0, 1.0)},
              "B": {"px": (0.6, 1.6), "py": (-1.0, 1.0)},
              "O": obstacle(mgr, problem.states, {"px": OBSTACLE[0], "py": OBSTACLE[1]},
                            problem.bits)}
    res = solve(predecessor(problem, comps), aut, labels, progress=False)
    assert res.game.fixed_point and res.winning.count() > 1000
    return problem, res


def _env(steps: int = 100):
    return gymnasium.make("redax/Dubins-v0", physical_actions=True, target=None,
                          obstacles=[OBSTACLE], max_episode_steps=steps)


def _policy(problem, controller) -> AutomatonPolicy:
    return AutomatonPolicy(controller, action_map=problem.action_of)


def test_closed_loop_visits_the_regions_in_order(seq) -> None:
    problem, res = seq
    rep = run_automaton(_env(), _policy(problem, res.controller), episodes=40,
                        max_steps=res.game.steps + 1)
    assert rep.reasons == ["accepted"] * 40
    states = res.controller.automaton.states
    for run in rep.runs:  # to_A, then to_B, then done: the index never falls
        assert np.all(np.diff(run) >= 0) and states[run[-1]] == "done"
    assert max(rep.steps) <= res.game.steps


def test_predict_carries_the_memory_in_state_and_resets_it(seq) -> None:
    problem, res = seq
    starts = sample_winning(res.controller, 2, 3)
    pairs = [_env() for _ in starts]
    obs = np.stack([e.reset(options={"state": s})[0] for e, s in zip(pairs, starts,
                                                                    strict=True)])
    alone = [_policy(problem, res.controller) for _ in starts]
    batch = _policy(problem, res.controller)
    state, start = None, np.array([True, True])
    done = batch.controller.automaton.index("done")
    for _ in range(res.game.steps):
        actions, state = batch.predict(obs, state, episode_start=start)
        start = np.array([False, False])
        for k, (env, pol) in enumerate(zip(pairs, alone, strict=True)):
            assert np.array_equal(actions[k], pol(obs[k])) and state[k] == pol.memory
            obs[k] = env.step(actions[k])[0]
        if np.all(state == done):
            break
    assert np.all(state == done)
    # a new episode in environment 0 starts its memory afresh; environment 1 keeps its own
    obs[0] = pairs[0].reset(options={"state": starts[0]})[0]
    _, again = batch.predict(obs, state, episode_start=np.array([True, False]))
    assert again[0] == res.controller.start(starts[:1])[0] and again[1] == done
    action, one = batch.predict(obs[0])
    assert action.shape == (2,) and one.shape == (1,) and one[0] == again[0]


def test_shield_tracks_the_memory_and_gets_a_random_agent_through(seq) -> None:
    problem, res = seq
    shield = ControllerShield(_env(), res.controller, action_map=problem.action_of)
    shield.action_space.seed(0)
    for start in sample_winning(res.controller, 10, 1):
        shield.reset(options={"state": start})
        for _ in range(res.game.steps):
            _, _, terminated, _, info = shield.step(shield.action_space.sample())
            assert not terminated and not info["shield"]["outside"]
            if shield.policy.automaton_state == "done":
                break
        assert shield.policy.automaton_state == "done"
    assert shield.total_interventions > 0


def test_saved_controller_decides_the_same_after_loading(seq, tmp_path) -> None:
    problem, res = seq
    path = tmp_path / "memory.redax"
    save_automaton_controller(path, res.controller, note="sequence")
    back = load_automaton_controller(path)
    assert back.meta == {"note": "sequence"} and back.automaton.to_dict() == \
        res.controller.automaton.to_dict()
    assert back.winning_set.count() == res.controller.winning_set.count()
    a, b = _policy(problem, res.controller), _policy(problem, back)
    rep = run_automaton(_env(), b, episodes=10, max_steps=res.game.steps + 1, seed=4)
    for traj in rep.trajectories:
        a.reset()
        b.reset()
        for obs in traj[:-1]:
            assert np.array_equal(a(obs), b(obs)) and a.memory == b.memory
    with pytest.raises(PersistError, match="not a 'controller'"):
        load_controller(path)
