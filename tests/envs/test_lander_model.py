"""The identified free-flight model of redax.models.lander_model against the pymunk simulator: the
same successors to ~1e-15, and its interval enclosure contains every pymunk successor, on 10^6
random one-frame samples and 10^5 nine-frame boxes (points drawn inside small boxes)."""

from __future__ import annotations

import numpy as np

from envs import REGION, LanderSimulator
from redax.core.interval import Interval
from redax.models.lander_model import LanderModel, engine_powers, lander_box


def _actions(rng: np.random.Generator, n: int) -> np.ndarray:
    act = rng.uniform(-1.0, 1.0, size=(n, 2))
    act[: n // 4, 0] = -1.0  # main engine off
    act[n // 4: n // 2, 1] = 0.0  # side engines off
    act[n // 2: 5 * n // 8, 1] = np.nextafter(0.5, 1.0)  # the paper's u2 = 0.5
    return act


def test_model_matches_pymunk_and_encloses_it_on_a_million_frames() -> None:
    rng = np.random.default_rng(0)
    n = 1_000_000
    x = rng.uniform(REGION[:, 0], REGION[:, 1], size=(n, 6))
    act = _actions(rng, n)
    real = LanderSimulator().step(x, act, steps=1)
    model = LanderModel(REGION).step(x, act, steps=1)
    assert np.abs(real - model).max() < 1e-14
    box = lander_box(Interval(x, x), act)
    assert box.contains(real).all()
    assert (box.width < 1e-10).all()  # tight: only rounding and the pad


def test_nine_frame_enclosure_of_boxes_contains_pymunk() -> None:
    rng = np.random.default_rng(1)
    n = 100_000
    lo = rng.uniform(REGION[:, 0], REGION[:, 1], size=(n, 6))
    width = rng.uniform(0.0, 0.05, size=(n, 6)) * (REGION[:, 1] - REGION[:, 0])
    hi = np.minimum(lo + width, REGION[:, 1])
    act = _actions(rng, n)
    box = Interval(lo, hi)
    for _ in range(9):
        box = lander_box(box, act)
    for corner in (lo, hi, rng.uniform(lo, hi)):
        assert box.contains(LanderSimulator().step(corner, act, steps=9)).all()


def test_engine_powers_follow_the_continuous_action_rule() -> None:
    p, s = engine_powers(np.array([[-1.0, 0.0], [0.0, 0.5], [0.32, -0.6], [1.0, 1.0]]))
    np.testing.assert_allclose(p, [0.0, 0.0, 0.66, 1.0])
    np.testing.assert_allclose(s, [0.0, 0.0, -0.6, 1.0])


def test_every_touchdown_in_the_landing_target_lands_with_the_engines_off() -> None:
    """The landing target's claim, checked in the environment: from states just above the
    ground with the target's px, vx, theta, omega and any descent speed of the domain, the
    lander comes to rest on the pad with the engines off."""
    import gymnasium

    import envs
    from redax.models.lander import LANDING_REGION, LANDING_TARGET

    box = np.array([LANDING_TARGET["px"], (0.0, 0.03), LANDING_TARGET["vx"],
                    (LANDING_REGION["vy"][0], 0.0), LANDING_TARGET["theta"],
                    LANDING_TARGET["omega"]])
    env = gymnasium.make("redax/LunarLander-v0")
    off = envs.paper_to_action(0.0, 0.0)
    rng = np.random.default_rng(2)
    reasons = []
    for _ in range(150):
        env.reset(options={"state": rng.uniform(box[:, 0], box[:, 1])})
        for _ in range(400):
            _, _, terminated, truncated, info = env.step(off)
            if terminated or truncated:
                break
        reasons.append(info["reason"])
    assert reasons == ["landed"] * len(reasons), sorted(set(reasons))
