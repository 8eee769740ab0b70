"""SCOTS's DC-DC boost converter (redax.models.scots_dcdc): the abstraction of a 41 x 40 grid
contains the true successors of random points (an exact flow, integrated much finer than the growth
bound does), the growth bound gives the same floats however its boxes are chunked, and the
full SCOTS grid wins SCOTS's 593,089 cells (real BDD engines)."""

from __future__ import annotations

import numpy as np
import pytest

from redax import Manager
from redax.abstraction.build import build, sample
from redax.abstraction.overapprox import GrowthBound
from redax.abstraction.samplers import Exhaustive, RandomBoxes
from redax.core.bitvec import code_bdd
from redax.models.scots_dcdc import (
    DCDC_MODES,
    DCDC_STATES,
    DCDC_TAU,
    dcdc_covers,
    dcdc_growth,
    dcdc_growth_bound,
    dcdc_matrices,
    dcdc_rhs,
    dcdc_specs,
    run_dcdc,
)

ETA = 0.01  # SCOTS's rounding keeps both ends of [1.15, 1.55]: 41 x 40 cells


def _flow(x: np.ndarray, mode: np.ndarray, steps: int = 400) -> np.ndarray:
    """The affine flow over tau by RK4 with `steps` steps (error far below a cell)."""
    u = np.asarray(DCDC_MODES)[mode][:, None]
    h = DCDC_TAU / steps
    for _ in range(steps):
        k1 = dcdc_rhs(x, u)
        k2 = dcdc_rhs(x + h / 2 * k1, u)
        k3 = dcdc_rhs(x + h / 2 * k2, u)
        k4 = dcdc_rhs(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _cube(mgr: Manager, spec, cells: dict[str, int]):
    """The minterm of one cell index per variable of `spec`."""
    node = mgr.true
    for name, var in {**spec.inputs, **spec.outputs}.items():
        if name in cells:
            space, bits = var if isinstance(var, tuple) else (var, var.num_bits)
            code = int(np.asarray(space.code_of_index(cells[name], bits)))
            node &= code_bdd(mgr, mgr.bits(name, bits), code)
    return node


def test_the_grid_is_scots():
    covers = dcdc_covers()
    assert [c.bins for c in covers.values()] == [800, 799]
    centres = [sum(c.cell_bounds(np.array([0, c.bins - 1]))) / 2 for c in covers.values()]
    assert np.allclose(centres, [[1.1505, 1.55], [5.4505, 5.8495]], atol=1e-12)
    a, growth, b = dcdc_matrices()
    assert np.all(growth >= a) and np.all(np.diag(growth[1]) == np.diag(a[1]))
    assert b[1] == 0.0 and growth[0, 0, 1] == 0.0 and growth[1, 0, 1] == -a[1, 0, 1] > 0


def test_the_abstraction_contains_the_true_successors():
    mgr = Manager()
    spec = dcdc_specs(mgr, eta=ETA)[0]
    f = build(mgr, sample(spec, None, Exhaustive(), dcdc_growth_bound()))
    covers = [spec.inputs[x][0] for x in DCDC_STATES]
    rng = np.random.default_rng(7)
    n = 600
    x0 = np.column_stack([c.lb + rng.uniform(0, 1, n) * (c.ub - c.lb) for c in covers])
    mode = rng.integers(0, 2, n)
    x1 = _flow(x0, mode)
    outs = mgr.bits_of(f.outputs)
    related = non_blocking = 0
    for k in range(n):
        cell = {x: int(c.index(x0[k, j])) for j, (x, c) in enumerate(zip(DCDC_STATES, covers,
                                                                         strict=True))}
        cell["u"] = int(mode[k])
        inputs = f.pred & _cube(mgr, spec, cell)
        if mgr.exist(outs, inputs) == mgr.false:
            continue  # the input blocks (its box may leave the grid): nothing to contain
        non_blocking += 1
        inside = all(c.contains(x1[k, j]) for j, c in enumerate(covers))
        assert inside, f"a non-blocking input {cell} has a successor off the grid"
        succ = {x + "_next": int(c.index(x1[k, j])) for j, (x, c) in
                enumerate(zip(DCDC_STATES, covers, strict=True))}
        assert (inputs & _cube(mgr, spec, succ)) != mgr.false, (cell, succ)
        related += 1
    assert non_blocking > n // 2 and related == non_blocking


def _growth_bound(disturbed: bool) -> GrowthBound:
    if not disturbed:
        return dcdc_growth_bound()

    def growth(u: np.ndarray) -> np.ndarray:  # the second mode 40x stiffer: two scalings s
        return dcdc_growth(u) * np.where(u[:, 0] > 1.5, 40.0, 1.0)[:, None, None]

    return GrowthBound(dcdc_rhs, growth, DCDC_TAU, 5, disturbance=lambda u: 1e-3 * u @ [[1, 2]],
                       measurement=[1e-4, 0.0])


@pytest.mark.parametrize("disturbed", [False, True])
def test_the_growth_bound_does_not_depend_on_the_chunks(disturbed):
    gb = _growth_bound(disturbed)
    rng = np.random.default_rng(3)
    n = 3000
    lo = np.column_stack([rng.uniform(1.15, 1.55, n), rng.uniform(5.45, 5.85, n)])
    hi = lo + rng.uniform(0, 1e-3, (n, 2))
    u = rng.choice(DCDC_MODES, (n, 1))
    whole = gb.bounds(None, lo, hi, u, 2, 0)
    for size, rows in ((1, 60), (7, n), (1000, n), (4096, n)):
        parts = [gb.bounds(None, lo[s:s + size], hi[s:s + size], u[s:s + size], 2, 0)
                 for s in range(0, rows, size)]
        for k in range(2):
            assert np.array_equal(np.concatenate([p[k] for p in parts]), whole[k][:rows]), size


@pytest.mark.parametrize("sampler", [Exhaustive(), RandomBoxes(3000, width=(0.02, 0.1))])
def test_the_samples_and_their_interface_do_not_depend_on_the_chunk_size(sampler):
    mgr = Manager()
    spec = dcdc_specs(mgr, eta=ETA)[0]
    runs = [sample(spec, None, sampler, dcdc_growth_bound(), chunk_size=c) for c in (None, 97)]
    for key in ("in_lo", "in_hi", "out_lo", "out_hi", "ok"):
        assert np.array_equal(getattr(runs[0], key), getattr(runs[1], key))
    assert build(mgr, runs[0]).pred == build(mgr, runs[1]).pred


def test_a_coarse_run_reports_its_stages():
    assert run_dcdc(Manager(), eta=ETA).winning == 0  # boxes of 0.01 grow off the grid
    run = run_dcdc(Manager(), eta=0.004)  # 100 x 100 cells
    assert run.game.fixed_point and 0 < run.winning < 100 * 100
    assert set(run.seconds) == {f"{s}{c}" for s in ("sampling", "merge", "abstraction",
                                                     "synthesis") for c in ("", "_cpu")}
    assert run.transitions == run.interface.meta["transitions"] > 0


@pytest.mark.slow
def test_the_scots_grid_wins_the_cells_scots_wins():
    run = run_dcdc(Manager())
    assert run.winning == 593_089  # SCOTS v0.2's controller.scs for this example lists these
    assert run.steps == 58 and run.transitions == 3_782_927
