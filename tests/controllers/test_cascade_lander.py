"""The lander's cascade in closed loop on `redax/LunarLander-v0`, flown frame by frame.

The default cascade is synthesized once for the module (a few minutes on oxidd), saved as one
file, and loaded back with `controllers.load_policy`. From the environment's own resets at
least 99% of the starts are winning and at least 99% land; every frame of every flight keeps
the attitude inside its step's envelope; every outer step ends inside the box the descent
model predicted from its start cell; the loaded policy pickles and follows SB3's `predict`.
"""

from __future__ import annotations

import pickle
from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers redax/LunarLander-v0)
from controllers import validate_from_reset
from controllers.cascade_policy import CascadePolicy
from controllers.load import load_policy
from redax.core.bdd import default_engine
from redax.core.interval import Interval
from redax.models.lander_cascade import REFERENCES, DescentModel, synthesize_lander_cascade
from redax.pipeline.cascade_file import save_cascade

RESETS = 200

pytestmark = [
    pytest.mark.skipif(
        default_engine() != "oxidd",
        reason="the full cascade synthesis runs in the default (oxidd) run; on CUDD the same "
               "game takes twice the minutes and checks nothing the engine tests do not"),
    # one xdist worker runs the module's tests (`--dist loadgroup` in pyproject): the cascade
    # fixture is synthesized once, and the longest unit of the suite is handed out first
    pytest.mark.xdist_group("lander_cascade"),
]


@pytest.fixture(scope="module")
def cascade(tmp_path_factory):
    c = synthesize_lander_cascade()
    assert c.game.fixed_point and c.game.controller is not None
    path = tmp_path_factory.mktemp("cascade") / "controller.redax"
    save_cascade(path, c.game.controller, c.inner, model="lunar_lander",
                 env_id="redax/LunarLander-v0")
    policy = load_policy(path)
    assert isinstance(policy, CascadePolicy)
    return c, policy, path


def test_lands_from_the_environments_own_resets(cascade) -> None:
    _, policy, _ = cascade
    env = gym.make("redax/LunarLander-v0")
    report = validate_from_reset(env, policy, episodes=RESETS, seed=0)
    reasons = Counter(report.reasons)
    assert np.mean(report.started_winning) >= 0.99, reasons
    assert report.successes >= 0.99 * RESETS, reasons
    won = np.flatnonzero(report.started_winning)
    landed = {i for i in range(RESETS) if report.reasons[i] == "landed"}
    assert sum(i in landed for i in won) >= 0.99 * len(won)
    assert not any(r in ("hull_contact", "hard_landing") for i, r in enumerate(report.reasons)
                   if report.started_winning[i]), reasons


def test_envelopes_and_predicted_boxes_hold_on_every_frame(cascade) -> None:
    c, policy, _ = cascade
    model = DescentModel(c.inner, list(REFERENCES))
    names = [*REFERENCES, "init"]
    outer = c.game.controller
    env = gym.make("redax/LunarLander-v0")
    frames = steps = 0
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        policy.reset()
        predicted = None
        for _ in range(1000):
            action = policy(obs)
            info = policy.last_info
            if info["idle"]:
                break
            step = c.inner.steps[info["source"], info["target"]]
            box = step.boxes[info["frame"]]
            assert box["theta"][0] <= obs[4] <= box["theta"][1], (seed, info)
            assert box["omega"][0] <= obs[5] <= box["omega"][1], (seed, info)
            frames += 1
            if info["frame"] == 0:
                slow = obs[[0, 2, 1, 3]]
                if predicted is not None:
                    assert np.all(predicted.lo[0, :4] <= slow), (seed, predicted, slow)
                    assert np.all(slow <= predicted.hi[0, :4]), (seed, predicted, slow)
                    steps += 1
                cell = outer.cells(np.append(slow, names.index(info["source"]))[None, :])[0]
                bounds = [s.cell_bounds(np.array([i]), outer.prec[x])
                          for (x, s), i in zip(outer.states.items(), cell, strict=True)]
                lo = np.array([[b[0][0] for b in bounds]])
                hi = np.array([[b[1][0] for b in bounds]])
                u = np.array([[float(info["outer"]["u1"]),
                               float(names.index(info["target"]))]])
                predicted = model.end_box(Interval(lo, hi), u)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    assert frames > 3000 and steps > 100  # 20 flights of about 200 frames before touchdown


def test_the_loaded_policy_pickles_and_follows_sb3_predict(cascade) -> None:
    _, policy, _ = cascade
    env = gym.make("redax/LunarLander-v0")
    copy = pickle.loads(pickle.dumps(policy))
    obs, _ = env.reset(seed=3)
    policy.reset()
    state = None
    for k in range(60):
        a1 = policy(obs)
        a2, state = copy.predict(obs, state, episode_start=np.array([k == 0]))
        assert np.array_equal(a1, a2)
        obs, *_ = env.step(a1)
    batch, mem = copy.predict(np.stack([obs, obs]), None)
    assert batch.shape == (2, 2) and mem.shape[0] == 2
    assert policy.is_winning(env.reset(seed=0)[0])
    assert not policy.is_winning(np.array([0.0, 1.0, 0.0, 0.0, 0.2, 0.0]))  # tilted start
