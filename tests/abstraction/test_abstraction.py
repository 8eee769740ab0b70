"""Sampling systems into interfaces: soundness, refinement order, blocking, determinism."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from envs import DubinsSimulator, LanderSimulator, paper_to_action
from redax import (
    DynamicCover,
    EmbeddedGrid,
    Empirical,
    Exhaustive,
    GrowthBound,
    Interface,
    InterfaceSpec,
    Manager,
    RandomBoxes,
    RedaxError,
    ShiftedGrids,
    SignatureMismatchError,
    SoundBox,
    UnknownVariableError,
    abstract,
)
from redax.abstraction.build import build, cell_box, declare_by_sharing, meeting_ranges, sample
from redax.abstraction.merge import product_bdds
from redax.abstraction.overapprox import _expm
from redax.models.dubins import DubinsModel, dubins_box, dubins_specs

POS = DynamicCover(-2.0, 2.0)


def sample_interfaces(mgr: Manager, s, rows) -> list[Interface]:
    """The sampled interfaces `I_j & O_j` of some rows of `s`."""
    ins, outs = s.spec.axes("inputs"), s.spec.axes("outputs")
    i = product_bdds(mgr, ins, s.in_lo[rows], s.in_hi[rows])
    o = product_bdds(mgr, outs, s.out_lo[rows], s.out_hi[rows])
    sig = ({a.name: a.space for a in ins}, {a.name: a.space for a in outs})
    prec = {a.name: a.bits for a in (*ins, *outs)}
    return [Interface.from_checked(mgr, *sig, a & b, prec) for a, b in zip(i, o, strict=True)]


@pytest.mark.parametrize("which", [0, 2])
def test_sound_dubins_contains_simulated_successors(which):
    spec = dubins_specs(6)[which]
    sim = DubinsSimulator()
    s = sample(spec, sim, RandomBoxes(400, width=(0.05, 0.2), seed=3), SoundBox(dubins_box))
    assert s.meta["sound"] is True and s.meta["samples"] == len(s) > 300
    axes = {a.name: a for a in spec.axes("inputs")}
    out = spec.axes("outputs")[0]
    rng = np.random.default_rng(0)
    k = 40
    n = len(s)
    states = np.empty((n, k, 3))
    controls = np.empty((n, k, 2))
    states[:, :, 0] = rng.uniform(-2, 2, (n, k))
    states[:, :, 1] = rng.uniform(-2, 2, (n, k))
    controls[:, :, 1] = rng.choice([-1.5, 0.0, 1.5], (n, k))
    cols = {"px": 0, "py": 1, "theta": 2}
    for v, name in enumerate(axes):
        a = axes[name]
        lo, hi = cell_box(a.space, a.bits, s.in_lo[:, v], s.in_hi[:, v])
        pts = lo[:, None] + rng.uniform(0, 1, (n, k)) * (hi - lo)[:, None]
        if name in cols:
            states[:, :, cols[name]] = pts
        else:
            controls[:, :, ["v", "omega"].index(name)] = pts
    states[:, :, 2] = np.mod(states[:, :, 2] + np.pi, 2 * np.pi) - np.pi
    succ = sim.step(states.reshape(-1, 3), controls.reshape(-1, 2)).reshape(n, k, 3)
    col = cols[spec.source(out.name)]
    ok = s.ok
    vals = succ[ok, :, col]
    idx = out.space.index(vals if out.periodic else np.clip(vals, -2, 2), out.bits)
    lo, hi = s.out_lo[ok, 0][:, None], s.out_hi[ok, 0][:, None]
    m = out.ncells
    assert np.all(((idx - lo) % m <= hi - lo) if out.periodic else ((lo <= idx) & (idx <= hi)))
    # the merged interface refines each of its samples
    mgr = Manager()
    f = build(mgr, s)
    rows = np.flatnonzero(ok)[:60]
    assert all(p <= f for p in sample_interfaces(mgr, s, rows))


def test_output_box_leaving_the_domain_blocks():
    spec = dubins_specs(5)[0]
    mgr = Manager()
    f = abstract(mgr, spec, DubinsModel(), Exhaustive(), SoundBox(dubins_box))
    nb = mgr.exist(f.output_bits, f.pred)
    ang = spec.axes("inputs")[1].space
    def cell(px, th, v):
        return (POS.point_bdd(mgr, "px", px, 5) & ang.point_bdd(mgr, "theta", th, 5)
                & spec.inputs["v"].point_bdd(mgr, "v", v))
    assert cell(1.9, 0.0, 0.5) & nb == mgr.false  # px + v cos(theta) > 2: blocks
    assert cell(1.9, np.pi - 0.1, 0.5) & nb != mgr.false  # heading back: accepted
    assert cell(0.0, 0.0, 0.5) & nb != mgr.false
    assert f.meta["blocked_samples"] > 0


class Identity:
    """x+ = x on [0, 1]^2: a sampler test bench (an analytic stand-in, not a product mock)."""

    state_names = ("x", "y")
    control_names = ()
    state_bounds = np.array([[0.0, 1.0], [0.0, 1.0]])
    control_bounds = np.zeros((0, 2))
    periodic = (False, False)

    def step(self, states, controls, steps=1):
        return np.array(states, dtype=float)


def identity_box(x, u):
    return x


def test_shifted_grids_induce_every_fine_cell():
    c = DynamicCover(0.0, 1.0)
    spec = InterfaceSpec(inputs={"x": (c, 4), "y": (c, 4)},
                         outputs={"x_next": (c, 4), "y_next": (c, 4)})
    mgr = Manager()
    sh = sample(spec, Identity(), ShiftedGrids(), SoundBox(identity_box))
    assert len(sh) == 8 * 8 + 7 * 7  # ~ p^N / 2^(N-1), against 256 fine cells
    fs = build(mgr, sh)
    fe = abstract(mgr, spec, Identity(), Exhaustive(), SoundBox(identity_box))
    assert fs.count_nb() == fe.count_nb() == 256
    interior = (c.box_bdd(mgr, "x", (1 / 16, 15 / 16), 4, inner=True)
                & c.box_bdd(mgr, "y", (1 / 16, 15 / 16), 4, inner=True))
    assert fs.pred & interior == fe.pred & interior  # each interior fine cell on its own
    # distinct output sets for distinct interior fine cells: cell j goes to cells j-1..j+1
    cells = np.arange(1, 15)
    for j in cells:
        sel = c.point_bdd(mgr, "x", (j + 0.5) / 16, 4) & c.point_bdd(mgr, "y", 0.5, 4)
        img = mgr.exist(mgr.bits("x", 4) + mgr.bits("y", 4), fs.pred & sel)
        want = c.box_bdd(mgr, "x_next", (j / 16 - 1e-9, (j + 1) / 16), 4) & c.box_bdd(
            mgr, "y_next", (0.5 - 1e-9, 9 / 16), 4)
        assert img == want


@pytest.mark.parametrize("which", [0, 2])
def test_exhaustive_and_shifted_abstract_the_finer_interface(which):
    mgr = Manager()
    fine_spec, coarse_spec = dubins_specs(6)[which], dubins_specs(5)[which]
    declare_by_sharing(mgr, [fine_spec])
    box = SoundBox(dubins_box)
    fine = abstract(mgr, fine_spec, DubinsModel(), Exhaustive(), box)
    shifted = abstract(mgr, fine_spec, DubinsModel(), ShiftedGrids(), box)
    coarse = abstract(mgr, coarse_spec, DubinsModel(), Exhaustive(), box)
    assert shifted <= fine and coarse <= fine
    # the shifted grids lose a little where the dynamics are not a translation (F_theta is)
    assert (fine <= shifted) == (which == 2)
    assert shifted.count_nb() > 0.9 * fine.count_nb()


def test_more_random_samples_never_shrink_the_abstraction():
    spec = dubins_specs(6)[0]
    mgr = Manager()
    box = SoundBox(dubins_box)
    fs = [abstract(mgr, spec, DubinsModel(), RandomBoxes(n, 0.08, seed=5), box)
          for n in (300, 1000, 3000)]
    nbs = [f.count_nb() for f in fs]
    assert nbs[0] < nbs[1] < nbs[2]
    assert fs[0] <= fs[1] <= fs[2]
    assert fs[2].meta["samples"] > fs[1].meta["samples"]


def test_parallel_and_serial_sampling_agree():
    spec = dubins_specs(5)[0]
    emp = Empirical(k=4, relative=0.1)
    args = (spec, DubinsSimulator(), RandomBoxes(3000, 0.1, seed=1), emp)
    mgr = Manager()
    serial = abstract(mgr, *args, executor="serial", chunk_size=700, check=False)
    pooled = abstract(mgr, *args, executor="process", chunk_size=700, check=False)
    with ThreadPoolExecutor(2) as pool:
        threaded = abstract(mgr, *args, executor=pool, chunk_size=700, check=False)
    assert serial.pred == pooled.pred == threaded.pred and serial.count_nb() > 0
    assert serial.meta["sound"] is False and serial.meta["overapprox"] == "empirical"


def test_empirical_bounds_contain_its_simulated_points():
    emp = Empirical(k=16, margin=0.0)
    sim = DubinsSimulator()
    lo = np.array([[0.0, 0.0, 3.0], [-1.0, 1.0, -0.2]])
    hi = np.array([[0.3, 0.2, 3.4], [-0.9, 1.1, 0.2]])
    u = np.array([[0.5, 1.5], [0.25, -1.5]])
    ylo, yhi = emp.bounds(sim, lo, hi, u, 1, seed=0)
    pts = emp.points(lo, hi, np.random.default_rng(0))
    assert pts.shape == (2, 1 + 8 + 16, 3)
    flat = pts.reshape(-1, 3).copy()
    flat[:, 2] = np.mod(flat[:, 2] + np.pi, 2 * np.pi) - np.pi
    succ = sim.step(flat, np.repeat(u, 25, 0))
    succ = succ.reshape(2, 25, 3)
    # theta crosses the wrap point in the first box: its bounds stay a short unwrapped interval
    assert yhi[0, 2] - ylo[0, 2] < 1.0
    th = ylo[:, None, 2] + np.mod(succ[:, :, 2] - ylo[:, None, 2], 2 * np.pi)
    assert np.all(th <= yhi[:, None, 2] + 1e-12)
    assert np.all((succ[:, :, :2] >= ylo[:, None, :2]) & (succ[:, :, :2] <= yhi[:, None, :2]))


def test_growth_bound_contains_linear_trajectories():
    a = np.array([[-1.0, 2.0], [-0.5, -0.3]])
    b = np.array([1.0, 0.5])
    metzler = np.where(np.eye(2, dtype=bool), a, np.abs(a))
    gb = GrowthBound(lambda x, u: x @ a.T + u * b, lambda u: metzler, tau=0.3, substeps=8)
    rng = np.random.default_rng(2)
    lo = rng.uniform(-1, 1, (50, 2))
    hi = lo + rng.uniform(0, 0.3, (50, 2))
    u = rng.choice([-1.0, 1.0], (50, 1))
    ylo, yhi = gb.bounds(None, lo, hi, u, 3, 0)
    flow = _expm(a * 0.9)  # exact solution over 3 steps of 0.3
    forced = np.linalg.solve(a, flow - np.eye(2)) @ b
    x0 = lo[:, None] + rng.uniform(0, 1, (50, 200, 2)) * (hi - lo)[:, None]
    x0[:, 0], x0[:, 1] = lo, hi
    x = x0 @ flow.T + u[:, None] * forced
    assert np.all((x >= ylo[:, None] - 1e-9) & (x <= yhi[:, None] + 1e-9))
    assert np.all(yhi - ylo < 3 * (hi - lo).max() + 1e-9)


def test_meeting_ranges_agree_with_box2bdd_ranges():
    rng = np.random.default_rng(4)
    for space in (POS, DynamicCover(-np.pi, np.pi, periodic=True)):
        lo = rng.uniform(-2.5, 2.5, 300)
        hi = lo + rng.uniform(0, 2, 300)
        first, last, ok = meeting_ranges(space, 5, lo, hi, pad=0.0)
        for j in range(300):
            if not ok[j]:
                assert not space.periodic and (lo[j] < -2 or hi[j] > 2)
                continue
            want = space.index_ranges((lo[j], hi[j]), 5, False, False, "v")
            got = [(first[j], last[j])] if last[j] < 32 else [(first[j], 31), (0, last[j] - 32)]
            cells = lambda rs: {i for p, q in rs for i in range(p, q + 1)}  # noqa: E731
            assert cells(got) == cells(want)


def test_controls_must_be_inputs_or_hidden():
    spec = dubins_specs(5)[0]
    bad = InterfaceSpec(inputs=spec.inputs, outputs=spec.outputs)
    with pytest.raises(SignatureMismatchError, match="omega"):
        sample(bad, DubinsModel(), Exhaustive(), SoundBox(dubins_box))


def test_a_spec_without_outputs_covers_every_hidden_control():
    spec = InterfaceSpec(inputs={"x": (DynamicCover(0.0, 1.0), 3)}, outputs={},
                         hidden_controls={"u": (0.0, 1.0)})
    s = sample(spec, None, Exhaustive(), SoundBox(lambda box, u: box))
    assert len(s) == 8 and s.out_lo.shape == (8, 0) and s.ok.all()
    assert s.meta["simulated_boxes"] == 16


def test_lander_interface_from_the_physics_engine():
    omega = DynamicCover(-0.6, 0.6)
    spec = InterfaceSpec(
        inputs={"omega": (omega, 4), "u2": EmbeddedGrid(3, -0.5, 0.5)},
        outputs={"omega_next": (omega, 4)}, period=9, hidden_controls={"u1": (0, .66, .83, 1)},
        to_controls=lambda c: paper_to_action(c["u1"], c["u2"]))
    mgr = Manager()
    f = abstract(mgr, spec, LanderSimulator(), ShiftedGrids(), Empirical(k=2, relative=0.05))
    assert f.meta["sound"] is False and f.meta["samples"] == (8 + 7) * 3
    assert f.count_nb() >= 3 * 12  # all but the edge cells that spin out of [-.6, .6]


class Affine:
    """x+ = A x + b u: the axis design of the empirical bound is exact for it."""

    state_names = ("a", "b", "c")
    control_names = ("u",)
    state_bounds = np.array([[-5.0, 5.0]] * 3)
    control_bounds = np.array([[-1.0, 1.0]])
    periodic = (False, False, False)
    A = np.array([[1.0, -0.4, 0.2], [0.3, 0.9, -0.7], [0.0, 0.5, 1.1]])

    def step(self, states, controls, steps=1):
        x = np.array(states, dtype=float)
        for _ in range(steps):
            x = x @ self.A.T + controls * np.array([0.1, 0.0, -0.2])
        return x


@pytest.mark.parametrize("axes", [1, 2])
def test_axis_design_gives_the_exact_image_box_of_an_affine_map(axes):
    rng = np.random.default_rng(7)
    lo = rng.uniform(-1, 0, (30, 3))
    hi = lo + rng.uniform(0.01, 0.5, (30, 3))
    u = rng.uniform(-1, 1, (30, 1))
    emp = Empirical(k=0, corners=False, axes=axes)
    assert emp.points_per_box(3) == 1 + 3 * axes
    ylo, yhi = emp.bounds(Affine(), lo, hi, u, 2, seed=0)
    a2 = Affine.A @ Affine.A
    c = Affine().step(0.5 * (lo + hi), u, 2)
    half = (0.5 * (hi - lo)) @ np.abs(a2).T
    assert np.allclose(ylo, c - half) and np.allclose(yhi, c + half)
    corners = Empirical(k=0, corners=True).bounds(Affine(), lo, hi, u, 2, seed=0)
    assert np.allclose(corners[0], ylo) and np.allclose(corners[1], yhi)


def test_states_and_their_successors_are_declared_interleaved():
    mgr = Manager()
    declare_by_sharing(mgr, dubins_specs(7))
    for x in ("px", "py", "theta"):
        levels = [mgr.level_of(f"{v}_{k}") for k in range(7) for v in (x, f"{x}_next")]
        assert levels == sorted(levels) and levels[-1] - levels[0] == 13


def test_specs_that_do_not_match_the_system_are_refused():
    spec = dubins_specs(5)[0]
    box = SoundBox(dubins_box)
    cases = [
        InterfaceSpec(inputs=spec.inputs, outputs={"z_next": (POS, 5)},
                      hidden_controls=spec.hidden_controls),
        InterfaceSpec(inputs=spec.inputs, outputs=spec.outputs, state_map={"q": "px"},
                      hidden_controls=spec.hidden_controls),
        InterfaceSpec(inputs=spec.inputs, outputs=spec.outputs, hidden_controls={"w": (0.0,)}),
    ]
    for bad in cases:
        with pytest.raises(UnknownVariableError):
            sample(bad, DubinsModel(), Exhaustive(), box)
    # a hidden state's domain is the system's unless given: narrowing py changes nothing for F_x
    narrow = InterfaceSpec(inputs=spec.inputs, outputs=spec.outputs,
                           hidden_controls=spec.hidden_controls, hidden_states={"py": (0, 0.1)})
    a = sample(narrow, DubinsModel(), Exhaustive(), box)
    b = sample(spec, DubinsModel(), Exhaustive(), box)
    assert np.array_equal(a.out_lo, b.out_lo) and np.array_equal(a.out_hi, b.out_hi)


def test_growth_bound_exponentials_are_computed_once_per_distinct_matrix():
    from redax.abstraction.overapprox import _expm_distinct

    rng = np.random.default_rng(5)
    distinct = rng.normal(size=(7, 3, 3)) * 0.4
    pick = rng.integers(0, 7, 5000)
    batch = distinct[pick]
    batch[::2] = -batch[::2]  # 14 distinct matrices, -0.0 and 0.0 alike
    got = _expm_distinct(batch)
    for k in (0, 1, 2, 4999):
        np.testing.assert_allclose(got[k], _expm(batch[k]), rtol=1e-13, atol=1e-15)
    same = (pick == pick[0]) & (np.arange(5000) % 2 == 0)  # the rows equal to batch[0]
    assert same.sum() > 100 and np.all(got[same] == got[0])


def test_the_default_order_puts_the_most_read_group_on_top_with_its_aliases():
    mgr = Manager()
    specs = dubins_specs(4)
    alias = InterfaceSpec(inputs={"heading": (specs[2].inputs["theta"][0], 4)},
                          outputs={"theta_next": specs[2].outputs["theta_next"]},
                          state_map={"heading": "theta"})
    groups = declare_by_sharing(mgr, [*specs, alias])
    assert groups[:2] == ["theta", "v"]  # theta is read by all four specs, v by three
    top = [mgr.level_of(f"{v}_0") for v in ("theta", "heading", "theta_next")]
    assert top == [0, 1, 2]  # the alias joins its state's group, the next copy comes last
    assert mgr.level_of("theta_next_3") < mgr.level_of("v_0")
    mgr = Manager()
    assert declare_by_sharing(mgr, specs, order=["px", "py"])[:3] == ["px", "py", "theta"]
    assert mgr.level_of("px_0") == 0 and mgr.level_of("px_next_0") == 1


def test_equally_read_groups_of_different_components_go_in_elimination_order():
    groups = declare_by_sharing(Manager(), dubins_specs(4))
    assert groups == ["theta", "v", "omega", "py", "px"]  # DecompCPre replaces py' before px'
    x, y, u = (DynamicCover(0.0, 1.0), 3), (DynamicCover(0.0, 1.0), 3), (DynamicCover(0.0, 1.0), 2)
    one = InterfaceSpec(inputs={"x": x, "y": y, "u": u}, outputs={"x_next": x, "y_next": y})
    assert declare_by_sharing(Manager(), [one]) == ["x", "y", "u"]  # one component: as declared
    coupled = [InterfaceSpec(inputs={"x": x, "y": y, "u": u}, outputs={"x_next": x}),
               InterfaceSpec(inputs={"x": x, "y": y, "u": u}, outputs={"y_next": y})]
    assert declare_by_sharing(Manager(), coupled) == ["x", "y", "u"]  # they read each other's
    apart = [InterfaceSpec(inputs={"x": x, "u": u}, outputs={"x_next": x}),
             InterfaceSpec(inputs={"u": u}, outputs={"y_next": y}),
             InterfaceSpec(inputs={"y": y, "u": u}, outputs={"z_next": x})]
    # x and y are read once each; y's producer does not read y, so y has the other reader
    assert declare_by_sharing(Manager(), apart)[1:3] == ["y", "x"]


def test_abstracting_a_problem_declares_its_order_first():
    from redax.models.dubins import dubins_problem
    from redax.pipeline.stages import abstract_problem

    problem = dubins_problem(4, mgr=Manager())
    fresh = Manager()
    problem.mgr = fresh  # a problem whose manager has declared nothing
    comps = abstract_problem(problem, DubinsModel(), Exhaustive(), SoundBox(dubins_box),
                             executor="serial")
    levels = {x: [fresh.level_of(f"{x}_next_{k}") - fresh.level_of(f"{x}_{k}") for k in range(4)]
              for x in ("px", "py", "theta")}
    assert all(d == [1, 1, 1, 1] for d in levels.values()) and fresh.level_of("theta_0") == 0
    assert all(c.meta["transitions"] >= c.count_nb() > 0 for c in comps.values())


class _DropsARow:
    """A box over-approximator that loses the last successor box of every chunk."""

    label, sound = "drops-a-row", True

    def bounds(self, system, lo, hi, u, period, seed):
        return lo[:-1], hi[:-1]


def test_a_task_that_returns_too_few_boxes_is_named() -> None:
    spec = InterfaceSpec(inputs={"x": (POS, 4)}, outputs={"x_next": (POS, 4)})
    with pytest.raises(RedaxError, match="sampling task 0 returned 15 successor boxes for 16"):
        sample(spec, None, Exhaustive(), _DropsARow())
