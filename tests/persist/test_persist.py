"""Saving and loading interfaces and controllers: round trips, fresh processes, bad files."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers import ControllerPolicy
from redax import DiscreteSet, DynamicCover, EmbeddedGrid, Interface, Manager, PersistError
from redax.abstraction.samplers import Exhaustive
from redax.files.bundle_format import MAGIC
from redax.files.persist import (
    Bundle,
    load_interface,
    read_bundle,
    read_document,
    save_interface,
    space_from_dict,
    space_to_dict,
    write_bundle,
)
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, synthesize
from redax.synthesis.controller import MemorylessController
from redax.synthesis.controller_files import load_controller, save_controller

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


@pytest.fixture(scope="module")
def dubins_controller():
    """A sound 5-bit Dubins reach controller."""
    from envs import DubinsSimulator

    problem = dubins_problem(5)
    comps = abstract_problem(problem, DubinsSimulator(), Exhaustive(), dubins_sound(),
                             executor="serial")
    result = synthesize(problem, comps)
    assert result.fixed_point and len(result.controller.levels) > 2
    return problem, result.controller


def _sample_interface(mgr: Manager) -> Interface:
    x = DynamicCover(0.0, 16.0)
    u = EmbeddedGrid(3, -1.0, 1.0)
    a = Interface.io_box(mgr, {"x": x, "u": u}, {"y": x}, {"x": (2, 9), "u": (0, 0)},
                         {"y": (3, 4.5)}, bits={"x": 4, "y": 5})
    b = Interface.io_box(mgr, {"x": x, "u": u}, {"y": x}, {"x": (7, 12), "u": (-1, 1)},
                         {"y": (4, 8)}, bits={"x": 4, "y": 5})
    return a | b


def test_interface_round_trip_same_and_fresh_manager(tmp_path):
    mgr = Manager()
    f = _sample_interface(mgr)
    f.meta["sampler"] = "hand-made"
    path = tmp_path / "f.redax"
    save_interface(path, f, note="two overlapping boxes")
    again = load_interface(path, mgr)
    assert again == f
    fresh = load_interface(path)
    assert fresh.mgr is not mgr
    assert fresh.prec == f.prec and set(fresh.inputs) == {"x", "u"}
    # u = 0: x cells 2..11 (both boxes); u = +-1: x cells 7..11 (the second box only)
    assert fresh.count_nb() == f.count_nb() == 10 + 2 * 5
    assert fresh.meta["sampler"] == "hand-made"


def test_interface_loads_in_a_fresh_process(tmp_path):
    mgr = Manager()
    f = _sample_interface(mgr)
    path = tmp_path / "f.redax"
    save_interface(path, f)
    code = ("import sys; from redax.files.persist import load_interface; "
            "f = load_interface(sys.argv[1]); print(f.count_nb(), f.nodes)")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                         text=True, check=True, cwd=ROOT)
    assert out.stdout.split() == [str(f.count_nb()), str(f.nodes)]


def test_controller_round_trip_gives_the_same_decisions(tmp_path, dubins_controller):
    problem, ctrl = dubins_controller
    path = tmp_path / "c.redax"
    save_controller(path, ctrl, system="dubins", period=1)
    loaded = load_controller(path)
    assert loaded.meta == {"system": "dubins", "period": 1}
    assert loaded.kind == ctrl.kind and loaded.prec == ctrl.prec
    assert np.array_equal(loaded.allowed_table(), ctrl.allowed_table())
    assert np.array_equal(loaded.level_table(), ctrl.level_table())
    rng = np.random.default_rng(1)
    obs = np.column_stack([rng.uniform(-2, 2, 500), rng.uniform(-2, 2, 500),
                           rng.uniform(-np.pi, np.pi, 500)])
    p1 = ControllerPolicy(ctrl, action_map=problem.action_of, choice="first",
                          on_outside="fallback", fallback_action=np.zeros(2))
    p2 = ControllerPolicy(loaded, action_map=problem.action_of, choice="first",
                          on_outside="fallback", fallback_action=np.zeros(2))
    assert np.array_equal(p1(obs), p2(obs))
    assert p1.is_winning(obs).sum() > 20  # 5 bits: about 7% of the domain is winning


def _rewrite_payload(path, change) -> None:
    """Rewrite a saved file's payload as an older (or broken) writer would have, checksum too."""
    mgr, b = read_bundle(path)
    payload = dict(b.payload)
    change(payload)
    write_bundle(path, mgr, Bundle(b.kind, b.roots, b.variables, payload))


def test_controller_files_written_with_the_game_key_still_load(tmp_path, dubins_controller):
    # Before controllers and checkpoints shared one writer, controller files keyed the game
    # kind "game" (checkpoints "kind"); both are read, a file with neither is refused.
    _, ctrl = dubins_controller
    path = tmp_path / "old.redax"
    save_controller(path, ctrl)
    assert read_bundle(path)[1].payload["kind"] == ctrl.kind
    _rewrite_payload(path, lambda p: p.update(game=p.pop("kind")))
    loaded = load_controller(path)
    assert loaded.kind == ctrl.kind == "reach"
    assert np.array_equal(loaded.allowed_table(), ctrl.allowed_table())
    _rewrite_payload(path, lambda p: p.pop("game"))
    with pytest.raises(PersistError, match="lacks the controller field 'kind'"):
        load_controller(path)


POWERS = (0.0, 0.66, 0.83, 1.0)


def _uneven_controller() -> MemorylessController:
    """Over x in [0, 4) (2 bits) and u in POWERS: every input allowed everywhere but u = 0 in
    the last cell [3, 4)."""
    mgr = Manager()
    x, u = DynamicCover(0.0, 4.0), DiscreteSet(4, POWERS)
    mgr.register("x", x)
    mgr.register("u", u)
    mgr.declare("x", "u", bits=2)
    off = mgr.cube({"x_0": True, "x_1": True, "u_0": False, "u_1": False})
    return MemorylessController(mgr, {"x": x}, {"u": u}, {"x": 2, "u": 2}, ~off, [mgr.true])


def test_discrete_set_values_round_trip_and_old_descriptions_load_as_indices():
    named = DiscreteSet(4, POWERS)
    d = space_to_dict(named)
    assert d == {"type": "DiscreteSet", "n": 4, "values": list(POWERS)}
    assert json.loads(json.dumps(d)) == d and space_from_dict(d) == named
    assert space_to_dict(DiscreteSet(4)) == {"type": "DiscreteSet", "n": 4}  # as before
    assert space_from_dict({"type": "DiscreteSet", "n": 4}) == DiscreteSet(4)
    with pytest.raises(PersistError, match="malformed space description"):
        space_from_dict({"type": "DiscreteSet", "n": 4, "values": [0.0, 1.0]})


def test_controller_files_keep_uneven_control_values(tmp_path):
    ctrl = _uneven_controller()
    want = [{"u": p} for p in POWERS]
    assert ctrl.inputs() == want and ctrl.allowed_inputs_point([1.5]) == want
    path = tmp_path / "c.redax"
    save_controller(path, ctrl)
    assert read_document(path)["variables"]["u"]["values"] == list(POWERS)
    loaded = load_controller(path)
    assert loaded.controls["u"] == ctrl.controls["u"]
    assert loaded.inputs() == want and loaded.allowed_inputs_point([1.5]) == want
    assert loaded.allowed_inputs_point([3.5]) == want[1:]


def test_controller_files_without_values_load_with_indices(tmp_path):
    # Earlier releases saved an uneven control's space as {"type": "DiscreteSet", "n": 4}
    # (their controllers handed back indices); such files load as they were written, and into
    # a manager that knows the control's values (a resumed game) they take those values.
    ctrl = _uneven_controller()
    path = tmp_path / "old.redax"
    save_controller(path, ctrl)
    mgr, b = read_bundle(path)
    write_bundle(path, mgr, Bundle(b.kind, b.roots, {**b.variables, "u": DiscreteSet(4)},
                                   b.payload))
    assert read_document(path)["variables"]["u"] == {"type": "DiscreteSet", "n": 4}
    old = load_controller(path)
    assert old.controls["u"] == DiscreteSet(4)
    assert old.inputs() == [{"u": 0}, {"u": 1}, {"u": 2}, {"u": 3}]
    assert old.allowed_inputs_point([3.5]) == [{"u": 1}, {"u": 2}, {"u": 3}]
    assert all(type(u["u"]) is int for u in old.allowed_inputs_point([0.5]))
    known = Manager()
    known.register("u", DiscreteSet(4, POWERS))
    into = load_controller(path, known)
    assert into.controls["u"] == DiscreteSet(4, POWERS)
    assert into.inputs() == [{"u": p} for p in POWERS]


def test_truncated_file_is_rejected(tmp_path):
    f = _sample_interface(Manager())
    path = tmp_path / "f.redax"
    save_interface(path, f)
    raw = path.read_bytes()
    for cut in (len(raw) // 3, len(raw) - 5):
        path.write_bytes(raw[:cut])
        with pytest.raises(PersistError, match="truncated"):
            load_interface(path)


def _header(path) -> tuple[dict, bytes]:
    """The JSON header of a binary file and the rest (the compressed nodes)."""
    raw = path.read_bytes()
    size = int.from_bytes(raw[8:16], "little")
    return json.loads(raw[16:16 + size]), raw[16 + size:]


def _write_header(path, doc: dict, blob: bytes) -> None:
    head = json.dumps(doc).encode()
    path.write_bytes(MAGIC + len(head).to_bytes(8, "little") + head + blob)


def test_corrupt_file_is_rejected_by_its_checksum(tmp_path):
    f = _sample_interface(Manager())
    path = tmp_path / "f.redax"
    save_interface(path, f)
    doc, blob = _header(path)
    doc["variables"]["x"]["ub"] = 32.0
    _write_header(path, doc, blob)
    with pytest.raises(PersistError, match="checksum"):
        load_interface(path)
    save_interface(path, f)
    raw = bytearray(path.read_bytes())
    raw[-3] ^= 0xFF  # one byte of the nodes
    path.write_bytes(bytes(raw))
    with pytest.raises(PersistError, match="checksum"):
        load_interface(path)


def test_incompatible_files_are_rejected(tmp_path, dubins_controller):
    _, ctrl = dubins_controller
    path = tmp_path / "c.redax"
    save_controller(path, ctrl)
    with pytest.raises(PersistError, match="holds a 'controller', not a 'interface'"):
        load_interface(path)
    doc, blob = _header(path)
    doc["format_version"] = 99
    _write_header(path, doc, blob)
    with pytest.raises(PersistError, match="format version 99"):
        load_controller(path)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"hello": "world"}))
    with pytest.raises(PersistError, match="not a redax file"):
        load_controller(other)
    with pytest.raises(PersistError, match="cannot read"):
        load_controller(tmp_path / "missing.redax")


def test_files_of_the_json_format_still_load(tmp_path, dubins_controller):
    """`dubins5_format1.redax` was written by the JSON writer of format version 1 (redax
    0.1.0 before the binary format) for the same 5-bit controller as the fixture."""
    _, ctrl = dubins_controller
    old = load_controller(os.path.join(DATA, "dubins5_format1.redax"))
    assert old.meta["env_id"] == "redax/Dubins-v0"
    assert np.array_equal(old.allowed_table(), ctrl.allowed_table())
    assert np.array_equal(old.level_table(), ctrl.level_table())
    assert (old.kind, old.prec, old.states) == (ctrl.kind, ctrl.prec, ctrl.states)
    for version in (1, 2):  # and both formats are written from the same bundle
        path = tmp_path / f"v{version}.redax"
        mgr, b = read_bundle(os.path.join(DATA, "dubins5_format1.redax"))
        write_bundle(path, mgr, b, version=version)
        assert read_document(path)["format_version"] == version
        again = load_controller(path)
        assert np.array_equal(again.allowed_table(), ctrl.allowed_table())
    # 15x smaller on CUDD, 8x on oxidd (whose JSON dump is smaller to begin with)
    assert os.path.getsize(tmp_path / "v2.redax") * 5 < os.path.getsize(tmp_path / "v1.redax")


def test_constant_roots_round_trip_in_both_formats(tmp_path):
    mgr = Manager()
    f = _sample_interface(mgr)
    for version in (1, 2):
        path = tmp_path / f"c{version}.redax"
        write_bundle(path, mgr, Bundle("interface-set", {"t": mgr.true, "f": mgr.false,
                                                         "g": f.pred}, f.vars), version)
        fresh, b = read_bundle(path)
        assert b.roots["t"] == fresh.true and b.roots["f"] == fresh.false
        assert read_bundle(path, mgr)[1].roots["g"] == f.pred


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.booleans(), min_size=4, max_size=4), max_size=12))
def test_node_tables_give_back_the_same_functions(rows):
    """`from_node_table(node_table(r)) == r` in the same manager, and the same truth table in
    a fresh one, for any set of 4-bit assignments (any Boolean function of 4 bits)."""
    mgr, fresh = Manager(), Manager()
    for m in (mgr, fresh):
        m.register("a", DynamicCover(0.0, 1.0))
        m.declare("a", bits=4)
    bits = mgr.bits("a")
    u = mgr.false
    for row in rows:
        u |= mgr.cube(dict(zip(bits, row, strict=True)))
    roots = {"u": u, "not_u": ~u, "t": mgr.true}
    table = mgr.node_table(roots)
    assert mgr.from_node_table(table) == roots
    back = fresh.from_node_table(table)["u"]
    assert fresh.count(back, 4) == mgr.count(u, 4) == len({tuple(r) for r in rows})
    for row in rows:
        assert back & fresh.cube(dict(zip(bits, row, strict=True))) != fresh.false


def test_saving_is_atomic(tmp_path, monkeypatch):
    """A save that dies before its final rename leaves the previous file intact and no
    temporary file behind."""
    import redax.files.persist as persist

    mgr = Manager()
    f = _sample_interface(mgr)
    path = tmp_path / "f.redax"
    save_interface(path, f)
    before = path.read_bytes()

    def crash(src, dst):
        raise OSError("power cut")

    monkeypatch.setattr(persist.os, "replace", crash)
    g = Interface.box_sink(mgr, {"x": f.inputs["x"]}, {"x": (0, 3)}, bits={"x": 4})
    with pytest.raises(OSError, match="power cut"):
        save_interface(path, g)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.redax"]


@pytest.mark.parametrize("content", [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe",
                                     b"\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03\xcb\xff",
                                     bytes(range(256))], ids=["png", "gzip", "random"])
def test_binary_files_are_refused_naming_the_file(tmp_path, content):
    from redax.synthesis.game_checkpoint import load_game_checkpoint

    bad = tmp_path / "picture.redax"
    bad.write_bytes(content)
    for load in (load_controller, load_interface, load_game_checkpoint):
        with pytest.raises(PersistError, match="picture.redax.*binary data"):
            load(bad)


def test_stale_temporaries_of_dead_processes_are_removed(tmp_path):
    from redax.files.persist import remove_stale_temporaries

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".tmp-{pid}-abcd.npz"
    mine = tmp_path / f".tmp-{os.getpid()}-efgh.redax"
    keep = tmp_path / "c.redax"
    for p in (stale, mine, keep):
        p.write_bytes(b"x")
    assert remove_stale_temporaries(tmp_path) == [str(stale)]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([mine.name, keep.name])


def test_saving_writes_nothing_but_the_file(tmp_path, monkeypatch, dubins_controller):
    """BDDs are dumped in memory: no folder or file appears beside the target, even for a
    moment (dd's own dump made a tmpXXXX/ folder beside it)."""
    import redax.files.persist as persist

    seen: list[list[str]] = []
    write = persist.atomic_write

    def spy(path, fn, suffix=""):
        seen.append(sorted(os.listdir(tmp_path)))
        write(path, fn, suffix)

    monkeypatch.setattr(persist, "atomic_write", spy)
    _problem, ctrl = dubins_controller
    save_controller(tmp_path / "c.redax", ctrl)
    assert seen == [[]] and sorted(os.listdir(tmp_path)) == ["c.redax"]


def test_a_controller_whose_pairs_ignore_a_control_loads_with_all_its_inputs(tmp_path) -> None:
    """No root depends on `u`'s bits: the file still declares them, and `inputs()` works."""
    from redax import load_controller, save_controller

    mgr = Manager()
    x = DynamicCover(0.0, 1.0)
    win = Interface.box_sink(mgr, {"x": x}, {"x": (0.0, 0.5)}, {"x": 2}, inner=True).pred
    mgr.register("u", EmbeddedGrid(3, -1.0, 1.0))
    mgr.ensure_bits("u", 2)
    c = MemorylessController(mgr, {"x": x}, {"u": EmbeddedGrid(3, -1.0, 1.0)},
                             {"x": 2, "u": 2}, win, [win])
    save_controller(tmp_path / "c.redax", c)
    back = load_controller(tmp_path / "c.redax")
    assert [u["u"] for u in back.inputs()] == [-1.0, 0.0, 1.0]
    assert len(back.allowed_inputs_point([0.1])) == 3
