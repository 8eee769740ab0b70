"""SCOTS v0.2's vehicle benchmark (redax.models.scots_vehicle, redax scots-vehicle): its grids,
target, obstacles and interfaces against SCOTS's own formulas evaluated by brute force in numpy, the
full run's 48,018 cells, and the program's files, exit codes and refusals (real BDD engines)."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from redax import Manager, UnknownVariableError, load_controller
from redax.core.bdd import default_engine
from redax.core.dense import grid_table
from redax.models.scots_vehicle import (
    SCOTS_VEHICLE,
    TAU,
    VEHICLE_OBSTACLES,
    abstract_vehicle,
    scots_values,
    vehicle_problem,
)
from redax_cli.scots_vehicle import main, parse
from tests.scripts.test_dubins_script import ROOT

ETA = 0.2
FIRST = np.array([0.0, 0.0, -17 * ETA])  # SCOTS's first grid points (n_l eta)
CELLS = (51, 51, 35)


def _centres(k: int) -> np.ndarray:
    """SCOTS's `itox`: the cell centres `first + i eta` of state k."""
    return FIRST[k] + np.arange(CELLS[k]) * ETA


def _scots_avoid(boxes) -> np.ndarray:
    """SCOTS's avoid test over (x1, x2): the centre within an obstacle widened by eta/2 + 1e-10."""
    x1, x2 = np.meshgrid(_centres(0), _centres(1), indexing="ij")
    c = ETA / 2 + 1e-10
    out = np.zeros(x1.shape, dtype=bool)
    for a, b, lo, hi in boxes:
        out |= (a - c <= x1) & (x1 <= b + c) & (lo - c <= x2) & (x2 <= hi + c)
    return out


def _plane(problem, pred) -> np.ndarray:
    """A set over (x1, x2, x3) as a dense table over (x1, x2), x3 projected out."""
    mgr = problem.mgr
    return grid_table(mgr, mgr.exist(mgr.bits("x3"), pred),
                      [(x, problem.states[x], problem.bits[x]) for x in ("x1", "x2")])


@pytest.fixture(scope="module")
def problem():
    return vehicle_problem(Manager())


def test_the_grids_are_scots(problem):
    assert [problem.states[x].ncells(problem.bits[x]) for x in ("x1", "x2", "x3")] == \
        list(CELLS)
    assert problem.states_total == 91_035
    for k, x in enumerate(("x1", "x2", "x3")):  # cell centres are SCOTS's grid points
        lo, hi = problem.states[x].cell_bounds(np.arange(CELLS[k]))
        assert np.allclose((lo + hi) / 2, _centres(k), atol=1e-12)
    values = scots_values(-1.0, 1.0, 0.3)
    assert len(values) == 7 and values == tuple(-3 * 0.3 + k * 0.3 for k in range(7))
    assert [problem.controls[u].num for u in ("u1", "u2")] == [7, 7]


def test_target_and_obstacles_are_the_cells_scots_marks(problem):
    x1, x2 = np.meshgrid(_centres(0), _centres(1), indexing="ij")
    target = (9 <= x1 - ETA / 2) & (x1 + ETA / 2 <= 9.5) & (0 <= x2 - ETA / 2) & \
        (x2 + ETA / 2 <= 0.5)
    avoid = _scots_avoid(VEHICLE_OBSTACLES)
    assert np.array_equal(_plane(problem, problem.target().pred), target)
    assert np.array_equal(_plane(problem, problem.avoid().pred), avoid)
    # both are products with all 35 headings
    assert problem.target().count() == 35 * target.sum() == 140
    assert problem.avoid().count() == 35 * avoid.sum() == 25_690


corner = st.integers(0, 100).map(lambda k: k / 10)  # on the cell faces and centres: the ties


@given(corner, corner, corner, corner)
def test_any_obstacle_avoids_the_cells_scots_avoids(problem, a, b, c, d):
    (a, b), (c, d) = sorted((a, b)), sorted((c, d))
    e = 1e-10
    other = dataclasses.replace(problem, avoid_boxes=[{"x1": (a - e, b + e),
                                                       "x2": (c - e, d + e)}])
    assert np.array_equal(_plane(other, other.avoid().pred), _scots_avoid([(a, b, c, d)]))


def _scots_posts(k: int, cells: np.ndarray, heading: np.ndarray, u: np.ndarray):
    """SCOTS's `compute_gb` for state k alone (its 1e-10 eta measurement heuristic included):
    out-of-domain flags and the first and last cell indices of the posts."""
    n = len(cells)
    x = np.zeros((n, 3))
    x[:, k] = _centres(k)[cells]
    x[:, 2] = _centres(2)[heading]
    z = ETA / 1e10
    r = np.full((n, 3), ETA / 2 + z)
    c = np.abs(u[:, 0]) * np.sqrt(np.tan(u[:, 1]) ** 2 / 4 + 1)
    r[:, 0] += c * r[:, 2] * TAU
    r[:, 1] += c * r[:, 2] * TAU

    def rhs(y):
        a = np.arctan(np.tan(u[:, 1]) / 2)
        return np.column_stack([u[:, 0] * np.cos(a + y[:, 2]) / np.cos(a),
                                u[:, 0] * np.sin(a + y[:, 2]) / np.cos(a),
                                u[:, 0] * np.tan(u[:, 1])])

    h = TAU / 10
    for _ in range(10):
        k1 = h * rhs(x)
        k2 = h * rhs(x + k1 / 2)
        k3 = h * rhs(x + k2 / 2)
        k4 = h * rhs(x + k3)
        x = x + (k1 + 2 * k2 + 2 * k3 + k4) / 6
    left, right = x[:, k] - r[:, k] - z, x[:, k] + r[:, k] + z
    low, high = FIRST[k] - ETA / 2, FIRST[k] + (CELLS[k] - 1) * ETA + ETA / 2
    out = (left <= low) | (right >= high)
    first = ((left - FIRST[k] + ETA / 2) / ETA).astype(np.int64)
    last = ((right - FIRST[k] + ETA / 2) / ETA).astype(np.int64)
    return out, first, last


def test_each_interface_is_scots_transition_function_of_its_state(problem):
    comps = abstract_vehicle(problem)
    values = np.array(scots_values(-1.0, 1.0, 0.3))
    for name, k in (("F_x1", 0), ("F_x2", 1), ("F_x3", 2)):
        f = comps[name]
        names = [*f.inputs, *f.outputs]
        rel = grid_table(problem.mgr, f.pred, [(v, f.vars[v], f.prec[v]) for v in names])
        if k < 2:
            assert names == [f"x{k + 1}", "x3", "u1", "u2", f"x{k + 1}_next"]
            cells, heading, i, j = np.indices(rel.shape[:-1]).reshape(4, -1)
        else:
            assert names == ["x3", "u1", "u2", "x3_next"]
            cells, i, j = np.indices(rel.shape[:-1]).reshape(3, -1)
            heading = cells
        out, first, last = _scots_posts(k, cells, heading, np.column_stack([values[i],
                                                                              values[j]]))
        q = np.arange(rel.shape[-1])
        scots = ~out[:, None] & (first[:, None] <= q) & (q <= last[:, None])
        assert np.array_equal(rel.reshape(len(cells), -1), scots), name


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("scots_vehicle")
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "scots_vehicle.py"),
                           "--out", str(out), "--no-progress", "--order", "x1,x2,x3,u1,u2"],
                          capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "MPLBACKEND": "Agg"}, timeout=600)
    return out, proc


def test_the_full_run_wins_scots_cells(full_run):
    out, proc = full_run
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["winning_cells"] == SCOTS_VEHICLE["winning_cells"] == 48_018
    assert s["winning_with_target"] == 48_018 + s["target_cells"] == 48_158
    assert (s["target_cells"], s["avoid_cells"], s["states_total"]) == (140, 25_690, 91_035)
    assert s["game_steps"] == 475 and s["fixed_point"] and s["matches_scots"] and s["sound"]
    assert s["engine"] == default_engine()
    assert s["order"] == s["order_asked"] == ["x1", "x2", "x3", "u1", "u2"]
    for stage in ("abstraction", "synthesis", "whole"):
        assert s[f"{stage}_seconds"] > 0 and s[f"{stage}_cpu_seconds"] > 0
    assert "48,018" in proc.stdout and "5.05" in proc.stdout and "0.29" in proc.stdout
    ctrl = load_controller(str(out / "controller.redax"))
    assert ctrl.winning_set.count() == 48_158 and ctrl.meta["winning_cells"] == 48_018
    assert (out / "winning_set.png").stat().st_size > 0


def test_a_capped_run_writes_its_summary_and_says_it_differs(tmp_path, capsys):
    out = tmp_path / "capped"
    code = main(["--steps", "20", "--out", str(out), "--no-progress", "--no-figures"])
    assert code == 3
    err = capsys.readouterr().err
    assert "FAILED" in err and "48,018" in err and "--steps 20" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["order_asked"] is None and not s["variable_order"]["given"]
    chosen = s["variable_order"]["chosen_by_game"]  # the game's choice between the layouts
    assert chosen["candidates"][0] == ["x3", "u1", "u2", "x2", "x1"]  # by sharing
    assert s["order"] == chosen["order"] == ["x1", "x2", "x3", "u1", "u2"]
    assert s["game_steps"] == 20 and not s["fixed_point"] and not s["matches_scots"]
    assert 0 < s["winning_cells"] < 48_018
    assert (out / "controller.redax").exists() and not (out / "winning_set.png").exists()


@pytest.mark.parametrize("flags, says", [
    (["--order", "x1,x9"], "argument --order: must name some of x1,x2,x3,u1,u2"),
    (["--order", "x1,x1"], "each at most once"),
    (["--order", ","], "argument --order"),
    (["--engine", "bdd"], "argument --engine: invalid choice"),
    (["--steps", "0"], "argument --steps: must be a whole number >= 1"),
])
def test_bad_flags_are_refused_with_the_flag_named(flags, says, capsys):
    with pytest.raises(SystemExit) as exc:
        parse(flags)
    assert exc.value.code == 2 and says in capsys.readouterr().err


def test_a_bad_order_is_refused_by_the_model_too():
    with pytest.raises(UnknownVariableError, match=r"x1.*x2.*x3.*u1.*u2.*\['x9'\]"):
        vehicle_problem(Manager(), order=["x9"])


def test_the_command_and_the_script():
    proc = subprocess.run([sys.executable, "-m", "redax_cli", "scots-vehicle", "--help"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0 and "usage: redax scots-vehicle" in proc.stdout
    with open(os.path.join(ROOT, "scripts", "scots_vehicle.py")) as fh:
        text = fh.read()
    assert "from redax_cli.scots_vehicle import main, parse" in text
    assert "sys.path" not in text and len(text.splitlines()) < 15
