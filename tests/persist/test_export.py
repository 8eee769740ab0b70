"""Controllers outside Python: the `.npz` lookup table (read by the numpy reader of
docs/export.md), the C source (compiled with the system's `cc`) and the Python policy agree."""

from __future__ import annotations

import ctypes
import math
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers import ControllerPolicy
from redax import ControllerError, DiscreteSet, DynamicCover, FixedCover, export_c, export_npz
from redax.export.export_c import c_source
from redax.export.lookup_table import LookupTable
from redax.synthesis.controller_files import load_controller
from redax_cli.export import parse
from redax_cli.main import main as redax_main

HERE = os.path.dirname(os.path.abspath(__file__))
DOCS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "docs", "export.md")
CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler `cc` on this machine")


@pytest.fixture(scope="module")
def controller():
    """The 5-bit Dubins reach controller (periodic theta, 6 inputs)."""
    return load_controller(os.path.join(HERE, "data", "dubins5_format1.redax"))


def docs_reader() -> dict:
    """The functions of the numpy reader in docs/export.md (its python block, minus the
    example lines that load a file)."""
    with open(DOCS) as fh:
        code = re.search(r"```python\n(.*?)```", fh.read(), re.S).group(1)
    code = code.split("\nt = np.load")[0]
    scope: dict = {}
    exec(compile(code, DOCS, "exec"), scope)
    return scope


def compile_c(folder, name: str):
    """The shared library of `folder/name.c`, compiled with `cc` (strict C99 warnings)."""
    lib = os.path.join(folder, f"lib{name}.so")
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror",
                    "-ffp-contract=off", "-shared", "-fPIC", "-o", lib,
                    os.path.join(folder, f"{name}.c"), "-lm"], check=True, capture_output=True)
    return ctypes.CDLL(lib)


def c_cells(lib, name: str, points: np.ndarray) -> np.ndarray:
    """`NAME_cell` of each point: the flat index, or -1 outside."""
    fn = getattr(lib, f"{name}_cell")
    fn.argtypes = [ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_long)]
    out = np.empty(len(points), dtype=np.int64)
    cell = ctypes.c_long()
    pts = np.ascontiguousarray(points, dtype=np.float64)
    for r, row in enumerate(pts):
        rc = fn(row.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), ctypes.byref(cell))
        out[r] = cell.value if rc == 0 else -1
    return out


def sample_points(controller, n: int = 10_000, seed: int = 0) -> np.ndarray:
    """10^4 random points (a tenth of each range outside the bounds, periodic states over
    three turns), then every face of every state and its two nextafter neighbours (the other
    states random inside), then values that are not finite."""
    rng = np.random.default_rng(seed)
    spaces = list(controller.states.values())
    lo = np.array([s.lb - (s.ub - s.lb) * (1.5 if s.periodic else 0.1) for s in spaces])
    hi = np.array([s.ub + (s.ub - s.lb) * (1.5 if s.periodic else 0.1) for s in spaces])
    rows = [rng.uniform(lo, hi, size=(n, len(spaces)))]
    inner = np.array([[s.lb, s.ub] for s in spaces])
    for k, (x, s) in enumerate(controller.states.items()):
        m = s.ncells(controller.prec[x])
        faces = s.faces(np.arange(m + 1), m)
        values = np.concatenate([faces, np.nextafter(faces, -math.inf),
                                 np.nextafter(faces, math.inf)])
        block = rng.uniform(inner[:, 0], inner[:, 1], size=(len(values), len(spaces)))
        block[:, k] = values
        rows.append(block)
    special = np.zeros((3 * len(spaces), len(spaces)))
    for k in range(len(spaces)):
        special[3 * k:3 * k + 3, k] = [math.nan, math.inf, -math.inf]
    rows.append(special)
    return np.concatenate(rows)


def test_table_c_and_policy_agree(controller, tmp_path):
    points = sample_points(controller)
    table = export_npz(controller, tmp_path / "table.npz")
    t = np.load(tmp_path / "table.npz")  # numpy alone, no pickles
    assert str(t["format"]) == "redax-lookup-table" and list(t["states"]) == list(
        controller.states)
    policy = ControllerPolicy(controller, on_outside="fallback", fallback_action=[0.0, 0.0])
    flat, inside = policy.cells(points)
    policy_cell = np.where(inside, flat, -1)
    _, info = policy.decide_batch(points)
    policy_pick = info["input_index"]
    assert (policy_cell >= 0).sum() > 5000 and (policy_cell < 0).sum() > 500
    assert (policy_pick >= 0).sum() > 300  # the winning set is 7% of the grid

    reader = docs_reader()
    doc_cell = np.array([reader["cell"](t, x) for x in points])
    assert np.array_equal(doc_cell, policy_cell)
    doc_allowed = [reader["allowed"](t, x) for x in points]
    for r in range(0, len(points), 7):
        want = policy.allowed_indices(points[r]).tolist() if policy_cell[r] >= 0 else []
        assert doc_allowed[r] == want, points[r]
    doc_pick = np.array([a[0] if a else -1 for a in doc_allowed])
    assert np.array_equal(doc_pick, policy_pick)
    assert np.array_equal(np.where(policy_cell >= 0, table.pick()[policy_cell], -1), policy_pick)

    if CC is None:
        pytest.skip("no C compiler `cc` on this machine: the table and the policy agree")
    export_c(controller, tmp_path, "dubins")
    lib = compile_c(tmp_path, name="dubins")
    assert np.array_equal(c_cells(lib, "dubins", points), policy_cell)
    pick, allowed = lib.dubins_pick, lib.dubins_allowed
    ptr = ctypes.POINTER(ctypes.c_double)
    u, mask = (ctypes.c_double * 2)(), (ctypes.c_ubyte * 1)()
    inputs = np.array([[c[n] for n in controller.controls] for c in controller.inputs()])
    for r, x in enumerate(np.ascontiguousarray(points)):
        j = pick(x.ctypes.data_as(ptr), u)
        assert j == (policy_pick[r] if policy_cell[r] >= 0 and policy_pick[r] >= 0
                     else -1 if policy_cell[r] < 0 else -2)
        if j >= 0:
            assert list(u) == inputs[j].tolist()
        n = allowed(x.ctypes.data_as(ptr), mask)
        if policy_cell[r] >= 0:
            assert mask[0] == t["mask"][policy_cell[r], 0]
            assert n == (len(doc_allowed[r]) or -2)


@needs_cc
@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=3,
                max_size=3))
def test_the_c_quantizer_is_space_index_for_any_floats(quantizer, values):
    """For any doubles (also huge, tiny, negative zero and not finite), the C cell is the one
    `Space.quantize` gives, or outside where it says outside."""
    lib, spaces = quantizer
    x = np.array([values])
    want, strides = 0, [spaces[1][1] * spaces[2][1], spaces[2][1], 1]
    for k, (space, m) in enumerate(spaces):
        idx, ok = space.quantize(x[:, k], None if not space.dynamic else int(math.log2(m)))
        if not ok[0]:
            want = -1
            break
        want += int(idx[0]) * strides[k]
    assert c_cells(lib, "q", x)[0] == want


@pytest.fixture(scope="module")
def quantizer(tmp_path_factory):
    """The C quantizer of three awkward covers: periodic [-pi, pi) in 2^7 cells, [0.1, 0.7] in
    2^5, and a FixedCover of [-1, 2.3] in 10 bins (faces that are not exact binary fractions)."""
    if CC is None:
        pytest.skip("no C compiler `cc` on this machine")
    spaces = [(DynamicCover(-math.pi, math.pi, periodic=True), 128),
              (DynamicCover(0.1, 0.7), 32), (FixedCover(-1.0, 2.3, 10), 10)]
    ncells = 128 * 32 * 10
    table = LookupTable(
        states=["a", "b", "c"], kind=[type(s).__name__ for s, _ in spaces],
        lb=np.array([s.lb for s, _ in spaces]), ub=np.array([s.ub for s, _ in spaces]),
        bits=np.array([7, 5, 4]), cells=np.array([m for _, m in spaces]),
        periodic=np.array([s.periodic for s, _ in spaces]), controls=["u"],
        inputs=np.array([[0.0]]), mask=np.zeros((ncells, 1), dtype=np.uint8),
        level=np.full(ncells, -1, dtype=np.int32))
    folder = tmp_path_factory.mktemp("quantizer")
    for path, text in zip(("q.h", "q.c"), c_source(table, "q"), strict=True):
        (folder / path).write_text(text)
    return compile_c(folder, name="q"), spaces


def test_the_c_quantizer_agrees_on_faces_of_awkward_covers(quantizer):
    lib, spaces = quantizer
    rng = np.random.default_rng(1)
    for k, (space, m) in enumerate(spaces):
        faces = space.faces(np.arange(m + 1), m)
        values = np.concatenate([faces, np.nextafter(faces, -math.inf),
                                 np.nextafter(faces, math.inf), faces + 7 * (space.ub - space.lb),
                                 faces - 3 * (space.ub - space.lb)])
        x = np.column_stack([rng.uniform(s.lb, s.ub, len(values)) for s, _ in spaces])
        x[:, k] = values
        want = np.zeros(len(x), dtype=np.int64)
        ok_all = np.ones(len(x), dtype=bool)
        for q, (s, mq) in enumerate(spaces):
            idx, ok = s.quantize(x[:, q], int(math.log2(mq)) if s.dynamic else None)
            want = want * mq + idx
            ok_all &= ok
        assert np.array_equal(c_cells(lib, "q", x), np.where(ok_all, want, -1))


def test_exports_refuse_what_they_cannot_quantize(controller, tmp_path):
    with pytest.raises(ControllerError, match="not a C identifier"):
        export_c(controller, tmp_path, "my-controller")
    with pytest.raises(ControllerError, match="exceeds max_cells = 1000"):
        export_npz(controller, tmp_path / "t.npz", max_cells=1000)
    from redax import Manager
    from redax.synthesis.controller import MemorylessController

    mgr = Manager()
    mgr.register("k", DiscreteSet(4))
    mgr.register("u", DiscreteSet(2))
    mgr.declare("k", "u", bits=2)
    ctrl = MemorylessController(mgr, {"k": DiscreteSet(4)}, {"u": DiscreteSet(2)},
                                {"k": 2, "u": 1}, mgr.true, [mgr.true])
    with pytest.raises(ControllerError, match="state k lies in DiscreteSet"):
        export_npz(ctrl, tmp_path / "t.npz")


def test_the_redax_export_command_writes_both(tmp_path, capsys):
    src = os.path.join(HERE, "data", "dubins5_format1.redax")
    assert redax_main(["export", src, "--npz", str(tmp_path / "t.npz"), "--c",
                       str(tmp_path / "c"), "--name", "dubins"]) == 0
    assert sorted(os.listdir(tmp_path / "c")) == ["dubins.c", "dubins.h"]
    assert np.load(tmp_path / "t.npz")["mask"].shape == (32 ** 3, 1)
    assert "32,768 cells x 6 inputs" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:  # neither --npz nor --c
        parse([src])
    assert exc.value.code == 2
