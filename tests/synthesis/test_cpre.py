"""ControlPre: the robust controlled predecessor equals Prop. 1's operator pipeline and the
original formula, with and without hiding the control; the state / control pairing is checked."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    ControlPre,
    DiscreteSet,
    DynamicCover,
    Interface,
    SignatureMismatchError,
    SynthesisError,
    UnknownVariableError,
    compose,
    ihide,
    ohide,
    rename,
)
from tests.synthesis.randsys import STATES, manager, random_sink, relation

F_SIG = (["x1", "x2", "u"], ["x1n", "x2n"])


@settings(max_examples=60)
@given(st.integers(0, 2**31), st.floats(0.0, 0.6), st.booleans(), st.floats(0.4, 0.95))
def test_cpre_equals_operator_pipeline(seed: int, p_block: float, fine: bool,
                                       density: float) -> None:
    mgr = manager()
    rng = random.Random(seed)
    f = relation(mgr, *F_SIG, rng, p_block)
    z = random_sink(mgr, rng, fine, density)
    pre = ControlPre(f, STATES, ["u"])
    zn = rename(z, {"x1": "x1n", "x2": "x2n"})
    pairs = ohide(["x1n", "x2n"], compose(f, zn))
    assert pre.pairs(z).pred == pairs.pred
    assert pre(z).pred == ihide("u", pairs).pred
    # the original formula E u. (E x+ F & A x+ (F => Z'))
    obits = mgr.bits_of(["x1n", "x2n"])
    orig = mgr.exist(obits, f.pred) & mgr.forall(obits, ~f.pred | zn.pred)
    assert pre.pairs_node(z.pred) == orig
    assert pre.pre_node(z.pred) == mgr.exist(mgr.bits_of(["u"]), orig)
    assert pre.nonblocking_node() == mgr.exist(obits, f.pred)


def test_cpre_result_signature() -> None:
    mgr = manager()
    rng = random.Random(0)
    f = relation(mgr, *F_SIG, rng)
    pre = ControlPre(f, STATES, ["u"])
    z = random_sink(mgr, rng, fine=True)
    out = pre(z)
    assert out.is_sink and set(out.inputs) == {"x1", "x2"}
    assert out.prec == {"x1": 3, "x2": 2}
    pairs = pre.pairs(z)
    assert set(pairs.inputs) == {"x1", "x2", "u"}
    assert pre.state_names == ["x1", "x2"] and pre.next_names == ["x1n", "x2n"]
    assert pre.control_spaces == {"u": DiscreteSet(2)}
    # cpre of the empty set is empty, of everything is the non-blocking states
    assert pre.pre_node(mgr.false) == mgr.false
    assert pre.pre_node(mgr.true) == mgr.exist(mgr.bits_of(["u", "x1n", "x2n"]), f.pred)


def test_internal_outputs_are_hidden_too() -> None:
    mgr = manager()
    rng = random.Random(5)
    f = relation(mgr, ["x1", "x2", "u"], ["x1n", "x2n", "w"], rng)
    pre = ControlPre(f, STATES, ["u"])
    z = random_sink(mgr, rng, p=0.8)
    obits = mgr.bits_of(["x1n", "x2n", "w"])
    zn = rename(z, {"x1": "x1n", "x2": "x2n"}).pred
    expected = mgr.exist(obits, f.pred) & mgr.forall(obits, ~f.pred | zn)
    assert pre.pairs_node(z.pred) == expected


def test_pairing_is_validated() -> None:
    mgr = manager()
    rng = random.Random(1)
    f = relation(mgr, *F_SIG, rng)
    with pytest.raises(UnknownVariableError, match="'y'"):
        ControlPre(f, [("y", "x1n"), ("x2", "x2n")], ["u"])
    with pytest.raises(UnknownVariableError, match="'yn'"):
        ControlPre(f, [("x1", "yn"), ("x2", "x2n")], ["u"])
    with pytest.raises(SynthesisError, match="is an input"):
        ControlPre(f, [("x1", "x2")], ["u"])
    with pytest.raises(UnknownVariableError, match="control 'v'"):
        ControlPre(f, STATES, ["v"])
    with pytest.raises(SynthesisError, match="also a state"):
        ControlPre(f, STATES, ["u", "x1"])
    with pytest.raises(SynthesisError, match="neither states nor controls"):
        ControlPre(f, STATES, [])
    with pytest.raises(SynthesisError, match="more than one"):
        ControlPre(f, [("x1", "x1n"), ("x1", "x2n")], ["u"])
    with pytest.raises(SynthesisError, match="pairs"):
        ControlPre(f, [("x1", "x1n", "x2")], ["u"])


def test_mismatched_state_spaces_are_refused() -> None:
    mgr = manager()
    a, b = DynamicCover(0.0, 1.0), DynamicCover(0.0, 2.0)
    f = Interface(mgr, {"p": a, "u": DiscreteSet(2)}, {"pn": b}, mgr.true, bits={"p": 2, "pn": 2})
    with pytest.raises(SignatureMismatchError, match="'p'"):
        ControlPre(f, [("p", "pn")], ["u"])


def test_sink_outside_the_states_is_refused() -> None:
    mgr = manager()
    rng = random.Random(2)
    f = relation(mgr, *F_SIG, rng)
    pre = ControlPre(f, STATES, ["u"])
    with pytest.raises(UnknownVariableError, match="'w'"):
        pre(Interface.sink(mgr, {"w": DynamicCover(-1.0, 1.0)}, bits={"w": 2}))
    with pytest.raises(SynthesisError, match="not a sink"):
        pre(f)
