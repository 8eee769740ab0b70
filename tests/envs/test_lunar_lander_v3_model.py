"""redax.models.lunar_lander_v3 against Gymnasium's own LunarLander-v3 (real Box2D, the `box2d`
extra): on a CI-sized sample of free-flight frames from seeds no fit used, `frame_box` of each
observed state contains the observed successor, the nominal model errs by the engines' random
thrust only, and the constants derived from Gymnasium's source agree with a least-squares
fit. Without Box2D: `frame_box` encloses `frame` on random boxes, and inputs are validated."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax.core.interval import Interval
from redax.errors import OutOfDomainError, SpaceError
from redax.models import lunar_lander_v3 as mdl
from redax.models.lander_model import engine_powers

FRAMES = 5_000
SEEDS = 20_000_000  # the fit uses seeds from 0, its cross-check seeds from 10^7
NO_BOX2D = "Box2D is not installed (pip install -e '.[box2d]')"


@pytest.fixture(scope="module")
def box2d_frames() -> dict[str, np.ndarray]:
    """Free-flight frames of LunarLander-v3 under the fit script's random flight."""
    pytest.importorskip("Box2D", reason=NO_BOX2D)
    from scripts.fit_lunar_lander_v3 import collect

    return collect(FRAMES, SEEDS, log=False)


def test_frame_box_contains_box2d_successors(box2d_frames: dict[str, np.ndarray]) -> None:
    """`frame_box` of each observed state (a point box) contains Box2D's successor, over every
    engine class and the legs' swing after reset."""
    x, y = box2d_frames["x"], box2d_frames["y"]
    p, s = engine_powers(box2d_frames["act"])
    assert len(x) == FRAMES and (box2d_frames["k"] < 30).any()  # leg swing after resets too
    assert ((p > 0) & (s != 0)).any() and ((p == 0) & (s == 0)).any()
    box = mdl.frame_box(Interval(x, x), p, s)
    assert box.contains(y).all()


def _rms(err: np.ndarray) -> np.ndarray:
    return np.sqrt((err**2).mean(axis=0))


def test_nominal_model_errs_by_the_engines_dispersion_only(
        box2d_frames: dict[str, np.ndarray]) -> None:
    """The model's RMS one-frame error per component, against doing nothing (`x+ = x`). The
    thrust is uniform in 50..150% of nominal (main) and 75..125% (side), so the model errs by an
    RMS of 0.5/sqrt(3) = 0.29 (0.25/sqrt(3) = 0.14) of the engine's push, the still prediction
    by all of it and gravity."""
    x, y = box2d_frames["x"], box2d_frames["y"]
    p, s = engine_powers(box2d_frames["act"])
    ratio = _rms(y - mdl.frame(x, p, s)) / _rms(y - x)
    assert (ratio < 0.5).all(), ratio
    off = p == 0
    ratio_side = _rms(y[off] - mdl.frame(x[off], p[off], s[off])) / _rms(y[off] - x[off])
    assert (ratio_side < 0.2).all(), ratio_side


def test_derived_constants_match_least_squares(box2d_frames: dict[str, np.ndarray]) -> None:
    """On this sample, the engines' and gravity's main terms within 3%, the kinematics within
    0.1%, and the side engine's smaller terms F, K1 within 25% (1% on the fit's 10^6 frames);
    D1, F1 (under 1% of D, F) are not identifiable under the engines' random thrust."""
    from scripts.fit_lunar_lander_v3 import least_squares

    tol = {"C": 0.03, "D": 0.03, "E": 0.03, "G": 0.03, "K0": 0.03, "F": 0.25, "K1": 0.25,
           "A": 1e-3, "B": 1e-3, "H": 1e-3, "LX": 1e-3, "LY": 1e-3}
    fits = least_squares(box2d_frames)
    for key, rel in tol.items():
        v = fits[key]
        assert abs(v["least_squares"] - v["derived"]) <= rel * abs(v["derived"]), (key, v)


def test_resets_lie_in_the_domain() -> None:
    """The model applies from the first observation: resets (seeds 0..199) lie in DOMAIN."""
    pytest.importorskip("Box2D", reason=NO_BOX2D)
    from scripts.lunar_lander_v3_resets import resets

    obs = resets(200)[:, :6]
    assert ((obs >= mdl.DOMAIN[:, 0]) & (obs <= mdl.DOMAIN[:, 1])).all()


def test_constants_are_measured_not_placeholders() -> None:
    assert (mdl.W0 > 0).all() and (mdl.WP > 0).all() and (mdl.WS > 0).all()
    assert (mdl.DOMAIN[:, 0] < mdl.DOMAIN[:, 1]).all()


N_BOXES = 64
_LEVEL = st.one_of(st.just(0.0), st.floats(0.5, 1.0))  # an engine's power: off or .5 to 1


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(_LEVEL, _LEVEL, st.sampled_from([-1.0, 1.0])), min_size=N_BOXES,
                max_size=N_BOXES), st.integers(0, 2**32 - 1))
def test_frame_box_contains_frame_on_random_boxes(powers: list[tuple[float, float, float]],
                                                  seed: int) -> None:
    """Points of boxes in DOMAIN (up to a tenth of its width per side): `frame` at each lies
    in `frame_box` of its box without any disturbance, so the interval arithmetic is sound."""
    rng = np.random.default_rng(seed)
    p, side, sign = np.array(powers).T
    s = sign * side
    lo_d, hi_d = mdl.DOMAIN[:, 0], mdl.DOMAIN[:, 1]
    lo = rng.uniform(lo_d, hi_d, size=(N_BOXES, 6))
    hi = np.minimum(lo + rng.uniform(0.0, 0.1, size=(N_BOXES, 6)) * (hi_d - lo_d), hi_d)
    box = mdl.frame_box(Interval(lo, hi), p, s, w=np.zeros(6))
    for pts in (lo, hi, rng.uniform(lo, hi), rng.uniform(lo, hi)):
        assert box.contains(mdl.frame(pts, p, s)).all()


def test_invalid_inputs_raise() -> None:
    x = np.zeros((2, 6))
    with pytest.raises(OutOfDomainError, match="p must be 0 or in"):
        mdl.frame(x, np.array([0.3, 1.0]), 0.0)
    with pytest.raises(OutOfDomainError, match=r"\|s\| must be 0 or in"):
        mdl.frame_box(Interval(x, x), 0.0, np.array([0.6, -0.2]))
    with pytest.raises(SpaceError, match=r"\(N, 6\)"):
        mdl.frame(np.zeros((2, 5)), 0.0, 0.0)
    with pytest.raises(SpaceError, match="scalar or"):
        mdl.disturbance(np.zeros(3), np.zeros(2))


def test_the_worst_case_of_full_main_power_still_falls() -> None:
    """The premise of `scripts/lunar_lander_v3_worst_case.py`: level, at full main power, the
    enclosure's lowest next vy is below vy, both with the measured bound and with the engine's
    dispersion alone (thrust factor 0.5: less than the weight)."""
    x = np.array([[0.0, 1.0, 0.0, -0.1, 0.0, 0.0]])
    box = mdl.frame_box(Interval(x, x), 1.0, 0.0)
    assert box.lo[0, 3] < x[0, 3] - 0.007  # -0.00746 per frame
    assert 0.5 * mdl.E + mdl.G < -0.003  # -0.00336 per frame
