"""SCOTS grids, the growth bound's disturbance / measurement / radius, and sampling without a
simulator (real CUDD, real interval arithmetic)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from redax import Manager, SpaceError
from redax.abstraction.build import InterfaceSpec, abstract
from redax.abstraction.grids import grid_cover, scots_points
from redax.abstraction.overapprox import Empirical, GrowthBound, SoundBox
from redax.abstraction.samplers import Exhaustive
from redax.core.spaces import DynamicCover, EmbeddedGrid


@given(st.integers(-400, 400), st.integers(2, 300), st.sampled_from([0.05, 0.1, 0.2, 0.25]))
def test_grid_points_are_the_multiples_of_eta_scots_keeps(k, n, eta):
    lb, ub = k * eta, (k + n) * eta
    first, count = scots_points(lb, ub, eta)
    # every grid point is a multiple of eta inside [lb - eta / 2, ub + eta / 2]
    assert lb - eta / 2 <= first * eta and (first + count - 1) * eta <= ub + eta / 2
    cover = grid_cover(lb, ub, eta)
    centres = sum(cover.cell_bounds(np.arange(cover.bins))) / 2
    assert np.allclose(centres, (first + np.arange(count)) * eta, atol=1e-9 * max(1, abs(ub)))


def test_scots_rounding_of_bounds_off_the_grid():
    assert scots_points(-1.1, 1.1, 0.3) == (-3, 7)       # -0.9 .. 0.9
    assert scots_points(0.0, 10.0, 0.2) == (0, 51)       # 0 .. 10, both ends on the grid
    cover = grid_cover(-1.1, 1.1, 0.3, strict=False)
    assert (cover.bins, cover.lb, cover.ub) == (7, pytest.approx(-1.05), pytest.approx(1.05))


def test_bad_grids_name_the_variable_and_the_rounding():
    with pytest.raises(SpaceError, match=r"'p'.*does not divide.*7 grid points -0\.9 \.\. 0\.9"):
        grid_cover(-1, 1, 0.3, name="p")
    with pytest.raises(SpaceError, match="'p' needs finite bounds lb < ub"):
        grid_cover(1, 1, 0.1, name="p")
    with pytest.raises(SpaceError, match="'theta'.*does not divide the period"):
        grid_cover(-math.pi, math.pi, 0.3, periodic=True, name="theta")
    assert grid_cover(-math.pi, math.pi, 2 * math.pi / 64, periodic=True).bins == 64


def _integrator(x, u):
    return np.column_stack([x[:, 1], u[:, 0]])


@given(st.floats(0.0, 0.2), st.floats(0.01, 0.5))
def test_disturbance_widens_the_radius_by_its_integral(w, tau):
    lo, hi = np.array([[0.0, 0.0]]), np.array([[0.1, 0.1]])
    u = np.zeros((1, 1))
    L = np.array([[0.0, 1.0], [0.0, 0.0]])
    plain = GrowthBound(_integrator, L, tau).bounds(None, lo, hi, u, 1, 0)
    noisy = GrowthBound(_integrator, L, tau, disturbance=[0.0, w]).bounds(None, lo, hi, u, 1, 0)
    # r' = L r + (0, w): r_v grows by w tau, r_p by w tau^2 / 2 (closed form for this L)
    grow = np.array([w * tau**2 / 2, w * tau])
    assert np.allclose(noisy[1] - plain[1], grow, atol=1e-12)
    assert np.allclose(plain[0] - noisy[0], grow, atol=1e-12)


def test_measurement_error_and_a_radius_function():
    lo, hi, u = np.array([[0.0, 0.0]]), np.array([[0.1, 0.1]]), np.zeros((1, 1))
    gb = GrowthBound(_integrator, None, 0.1, radius=lambda r, u: 2 * r, measurement=0.01)
    ylo, yhi = gb.bounds(None, lo, hi, u, 1, 0)
    assert np.allclose(yhi - ylo, 2 * (0.1 + 0.02))
    box = SoundBox(lambda x, u: x, measurement=0.01).bounds(None, lo, hi, u, 1, 0)
    assert np.allclose(box[0], -0.01) and np.allclose(box[1], 0.11)


def test_dynamics_with_the_wrong_shape_or_nan_are_named():
    lo, hi, u = np.zeros((3, 2)), np.full((3, 2), 0.1), np.zeros((3, 1))
    sys = type("S", (), {"state_names": ("p", "v")})()
    with pytest.raises(SpaceError, match=r"f\(x, u\) returned shape \(3, 1\), not \(3, 2\)"):
        GrowthBound(lambda x, u: x[:, :1], np.zeros((2, 2)), 0.1).bounds(sys, lo, hi, u, 1, 0)
    with pytest.raises(SpaceError, match="NaN for state 'v'"):
        GrowthBound(lambda x, u: np.column_stack([x[:, 0], np.full(len(x), np.nan)]),
                    np.zeros((2, 2)), 0.1).bounds(sys, lo, hi, u, 1, 0)
    with pytest.raises(SpaceError, match="exactly one of a growth matrix"):
        GrowthBound(_integrator, None, 0.1)


def test_abstract_without_a_simulator_equals_abstract_with_one():
    pos = DynamicCover(-1.0, 1.0)
    spec = InterfaceSpec(inputs={"p": (pos, 5), "v": (pos, 5), "u": EmbeddedGrid(3, -1, 1)},
                         outputs={"p_next": (pos, 5), "v_next": (pos, 5)})
    gb = GrowthBound(_integrator, np.array([[0.0, 1.0], [0.0, 0.0]]), 0.2, disturbance=0.01)
    model = type("M", (), {"state_names": ("p", "v"), "control_names": ("u",),
                           "state_bounds": np.array([[-1.0, 1.0], [-1.0, 1.0]]),
                           "control_bounds": np.array([[-1.0, 1.0]]),
                           "periodic": (False, False)})()
    mgr = Manager()
    a = abstract(mgr, spec, None, Exhaustive(), gb, executor="serial")
    b = abstract(mgr, spec, model, Exhaustive(), gb, executor="serial")
    assert a.pred == b.pred and a.count_nb() > 0
    with pytest.raises(SpaceError, match="simulates the system: give the simulator"):
        abstract(mgr, spec, None, Exhaustive(), Empirical())
