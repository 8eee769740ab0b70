"""Every error the core raises, with a message that names the variables involved."""

from __future__ import annotations

import re

import numpy as np
import pytest

from redax import (
    CompositionError,
    DiscreteSet,
    DynamicCover,
    EmbeddedGrid,
    FixedCover,
    Interface,
    Manager,
    NotASinkError,
    NotRefinableError,
    OutOfDomainError,
    PrecisionError,
    RedaxError,
    SignatureMismatchError,
    SpaceError,
    UnknownVariableError,
)
from redax.core.ops import coarsen, compose, ihide, ohide, refine, refine_all, rename, series

X = DynamicCover(0.0, 8.0)
Y = DynamicCover(-1.0, 1.0)


@pytest.fixture
def f(mgr: Manager) -> Interface:
    """F(x -> y) at 3 bits each."""
    return Interface.io_box(mgr, {"x": X}, {"y": Y}, {"x": (0, 8)}, {"y": (0, 0.5)},
                            bits={"x": 3, "y": 3})


# ------------------------------------------------------------------------------ out of domain
@pytest.mark.parametrize(
    ("space", "value", "pattern"),
    [
        (X, 8.5, r"speed = \[8\.5\] lies outside \[0\.0, 8\.0\]"),
        (X, -0.1, r"speed = \[-0\.1\] lies outside"),
        (X, float("nan"), r"speed = \[nan\] is not finite"),
        (DynamicCover(0, 1, periodic=True), float("inf"), r"speed = \[inf\] is not finite"),
        (FixedCover(0, 1, 5), 1.5, r"speed = \[1\.5\] lies outside"),
        (EmbeddedGrid(3, -1, 1), 1.5, r"speed = \[1\.5\] lies outside the grid"),
        (DiscreteSet(4), 2.5, r"speed = \[2\.5\] is not an integer in 0\.\.3"),
        (DiscreteSet(4), 4, r"speed = \[4\.0\] is not an integer"),
    ],
)
def test_point_out_of_domain(space, value, pattern) -> None:
    n = 3 if space.num_bits is None else None
    with pytest.raises(OutOfDomainError, match=pattern):
        space.bits_of_point(value, n, name="speed")
    with pytest.raises(OutOfDomainError, match=pattern):
        space.index([0.0, value], n, name="speed")


@pytest.mark.parametrize(
    ("space", "box", "pattern"),
    [
        (X, (7.0, 9.0), r"box of x \[7\.0, 9\.0\] reaches outside the space \[0\.0, 8\.0\]"),
        (X, (5.0, 4.0), r"box of x \[5\.0, 4\.0\] is empty"),
        (X, (0.0, float("inf")), r"box of x \[0\.0, inf\] is not finite"),
        (DynamicCover(0, 1, periodic=True), (0.0, float("nan")), r"box of x .* is not finite"),
        (FixedCover(0, 1, 3), (-0.5, 0.5), r"box of x \[-0\.5, 0\.5\] reaches outside"),
        (EmbeddedGrid(3, -1, 1), (0.0, 2.0), r"box of x \[0\.0, 2\.0\] reaches outside the grid"),
        (DiscreteSet(4), (1, 7), r"box of x \[1\.0, 7\.0\] reaches outside 0\.\.3"),
        (DiscreteSet(4), (2, 1), r"box of x \[2\.0, 1\.0\] is empty"),
    ],
)
def test_box_out_of_domain(mgr: Manager, space, box, pattern) -> None:
    mgr.register("x", space)
    n = 3 if space.num_bits is None else None
    with pytest.raises(OutOfDomainError, match=pattern):
        space.box_bdd(mgr, "x", box, n)


def test_box_sink_out_of_domain_names_the_variable(mgr: Manager) -> None:
    with pytest.raises(OutOfDomainError, match=r"box of theta \[-1\.0, 0\.5\]"):
        Interface.box_sink(mgr, {"theta": X}, {"theta": (-1.0, 0.5)}, bits={"theta": 3})


def test_unused_code_of_fixed_cover_is_out_of_domain() -> None:
    with pytest.raises(OutOfDomainError, match=r"\(True, True, False\) is an unused code"):
        FixedCover(0, 1, 5).box_of_bits((True, True, False))


def test_unused_codes_of_periodic_fixed_cover_are_out_of_domain() -> None:
    ring = FixedCover(0, 1, 6, periodic=True)  # 3 bits: cyclic Gray code skips two codes
    used = {int(c) for c in ring.code_of_index(np.arange(6))}
    assert len(used) == 6
    for code in set(range(8)) - used:
        bv = tuple(bool((code >> (2 - k)) & 1) for k in range(3))
        with pytest.raises(OutOfDomainError, match=r"is an unused code of FixedCover"):
            ring.index_of_bits(bv)


# ------------------------------------------------------------------------------ unknown variables
def test_ohide_of_a_non_output(f: Interface) -> None:
    with pytest.raises(UnknownVariableError, match=r"\['x'\] are not outputs .*outputs: \['y'\]"):
        ohide("x", f)
    with pytest.raises(UnknownVariableError, match=r"\['w'\] are not outputs"):
        ohide(["y", "w"], f)


def test_ihide_of_a_non_input(mgr: Manager) -> None:
    sink = Interface.box_sink(mgr, {"x": X}, {"x": (1, 2)}, bits={"x": 3})
    with pytest.raises(UnknownVariableError, match=r"\['v'\] are not inputs .*inputs: \['x'\]"):
        ihide("v", sink)


def test_rename_of_a_non_variable(f: Interface) -> None:
    with pytest.raises(UnknownVariableError, match=r"\['q'\] are not variables"):
        rename(f, {"q": "p"})


def test_rename_merging_two_variables(f: Interface) -> None:
    with pytest.raises(SignatureMismatchError, match=r"would merge variables \['y'\]"):
        rename(f, {"x": "y"})


def test_precision_for_a_non_variable(mgr: Manager) -> None:
    with pytest.raises(UnknownVariableError, match=r"precision given for \['zz'\]"):
        Interface(mgr, {"x": X}, {}, mgr.true, bits={"x": 2, "zz": 3})


def test_coarsen_of_a_non_variable(f: Interface) -> None:
    with pytest.raises(UnknownVariableError, match=r"\['zz'\] are not variables"):
        coarsen(f, {"zz": 1})


def test_predicate_reading_a_bit_not_in_the_signature(mgr: Manager) -> None:
    mgr.register("y", Y)
    mgr.register("x", X)
    pred = mgr.var(mgr.bits("y", 2)[1]) & mgr.var(mgr.bits("x", 1)[0])
    with pytest.raises(UnknownVariableError,
                       match=r"depends on bit 'y_1' of 'y', which is not in the signature"):
        Interface(mgr, {"x": X}, {}, pred)


def test_predicate_reading_beyond_a_fixed_precision(mgr: Manager) -> None:
    d = DiscreteSet(4)  # 2 bits
    mgr.register("k", d)
    with pytest.raises(UnknownVariableError, match=r"reads bit 2 of 'k', beyond its 2-bit"):
        Interface(mgr, {"k": d}, {}, mgr.var(mgr.bits("k", 3)[2]))


def test_unknown_variable_in_manager_and_box(mgr: Manager) -> None:
    with pytest.raises(UnknownVariableError, match=r"unknown variable 'ghost'"):
        mgr.bits("ghost", 2)
    with pytest.raises(UnknownVariableError, match=r"unknown variable 'ghost'"):
        mgr.space("ghost")
    with pytest.raises(UnknownVariableError, match=r"declare 'ghost'"):
        mgr.declare("ghost", bits=2)
    with pytest.raises(UnknownVariableError, match=r"box names \['w'\]"):
        Interface.box_sink(mgr, {"x": X}, {"w": (0, 1)}, bits={"x": 3})


def test_bad_variable_names(mgr: Manager) -> None:
    with pytest.raises(SpaceError, match=r"'px_1' must be an identifier"):
        mgr.register("px_1", X)
    with pytest.raises(SpaceError, match=r"'2x' must be an identifier"):
        mgr.register("2x", X)


def test_unknown_variable_error_message_is_not_quoted() -> None:
    err = UnknownVariableError("unknown variable 'q'")
    assert str(err) == "unknown variable 'q'"
    assert isinstance(err, KeyError) and isinstance(err, RedaxError)


# ------------------------------------------------------------------------------ signatures
def test_refine_of_different_signatures(mgr: Manager, f: Interface) -> None:
    g = Interface.io_box(mgr, {"x": X}, {"z": Y}, {"x": (0, 8)}, {"z": (0, 0.5)},
                         bits={"x": 3, "z": 3})
    with pytest.raises(SignatureMismatchError,
                       match=r"identical signatures: inputs \['x'\] vs \['x'\], "
                             r"outputs \['y'\] vs \['z'\]"):
        refine(f, g)
    with pytest.raises(SignatureMismatchError, match=r"refines needs identical signatures"):
        _ = f <= g


def test_mixing_managers(f: Interface) -> None:
    other = Manager()
    g = Interface.io_box(other, {"x": X}, {"y": Y}, {"x": (0, 8)}, {"y": (0, 0.5)},
                         bits={"x": 3, "y": 3})
    with pytest.raises(SignatureMismatchError, match=r"live in different managers"):
        refine(f, g)
    z = Interface.box_sink(other, {"y": Y}, {"y": (0, 1)}, bits={"y": 2})
    with pytest.raises(SignatureMismatchError, match=r"live in different managers"):
        compose(f, z)


def test_one_name_bound_to_two_spaces(mgr: Manager) -> None:
    mgr.register("x", X)
    with pytest.raises(SignatureMismatchError, match=r"variable 'x' is bound to DynamicCover"):
        mgr.register("x", DynamicCover(0.0, 9.0))
    with pytest.raises(SignatureMismatchError, match=r"variable 'x' is bound"):
        Interface.box_sink(mgr, {"x": FixedCover(0, 8, 8)}, {"x": (0, 1)})


def test_variable_both_input_and_output(mgr: Manager) -> None:
    with pytest.raises(SignatureMismatchError, match=r"\['x'\] are both inputs and outputs"):
        Interface(mgr, {"x": X}, {"x": X})


def test_refine_all_of_nothing() -> None:
    with pytest.raises(SignatureMismatchError, match=r"at least one interface"):
        refine_all([])


# ------------------------------------------------------------------------------ composition
def test_composition_with_shared_outputs(mgr: Manager, f: Interface) -> None:
    g = Interface.io_box(mgr, {"u": X}, {"y": Y}, {"u": (0, 8)}, {"y": (0, 0.5)},
                         bits={"u": 3, "y": 3})
    with pytest.raises(CompositionError, match=r"share outputs \['y'\]"):
        compose(f, g)
    h = Interface.box_source(mgr, {"w": X}, {"w": (0, 1)}, bits={"w": 3})
    with pytest.raises(CompositionError, match=r"share outputs \['y'\]"):
        compose(f, h, g)


def test_feedback_loop_in_binary_compose(mgr: Manager, f: Interface) -> None:
    back = Interface.io_box(mgr, {"y": Y}, {"x": X}, {"y": (-1, 1)}, {"x": (0, 1)},
                            bits={"y": 3, "x": 3})
    with pytest.raises(CompositionError, match=r"feedback loop: \['y'\] flow .* \['x'\] flow back"):
        compose(f, back)
    with pytest.raises(CompositionError, match=r"feeds \['x'\] back"):
        series(f, back)


def test_feedback_loop_in_nary_compose(mgr: Manager, f: Interface) -> None:
    g = Interface.io_box(mgr, {"y": Y}, {"z": X}, {"y": (-1, 1)}, {"z": (0, 1)},
                         bits={"y": 3, "z": 3})
    h = Interface.io_box(mgr, {"z": X}, {"x": X}, {"z": (0, 8)}, {"x": (0, 1)},
                         bits={"z": 3, "x": 3})
    with pytest.raises(CompositionError,
                       match=r"feedback loop among .* through variables \['x', 'y', 'z'\]"):
        compose(f, g, h)
    assert set(compose(f, g).outputs) == {"y", "z"}  # without h the chain is fine


def test_series_feeding_back_and_parallel_of_connected(mgr: Manager, f: Interface) -> None:
    z = Interface.box_sink(mgr, {"y": Y}, {"y": (0, 1)}, bits={"y": 3})
    with pytest.raises(CompositionError, match=r"connected through \['y'\]; use >>"):
        _ = f * z
    with pytest.raises(CompositionError, match=r"feeds \['y'\] back into"):
        series(z, f)
    with pytest.raises(CompositionError, match=r"at least one interface"):
        compose()


# ------------------------------------------------------------------------------ refinability
def test_not_refinable_names_the_input_box(mgr: Manager) -> None:
    ins, outs = {"x": X}, {"y": Y}
    f1 = Interface.io_box(mgr, ins, outs, {"x": (2, 4)}, {"y": (-1.0, -0.5)},
                          bits={"x": 3, "y": 3})
    f2 = Interface.io_box(mgr, ins, outs, {"x": (3, 5)}, {"y": (0.5, 1.0)},
                          bits={"x": 3, "y": 3})
    # both accept x cell [3, 4) and their outputs are disjoint there
    with pytest.raises(NotRefinableError,
                       match=re.escape("not shared refinable: both accept input {x in [3, 4]}")):
        refine(f1, f2)
    with pytest.raises(NotRefinableError, match=r"\{x in \[3, 4\]\}"):
        _ = f1 | f2
    assert refine(f1, f2, check=False).count_nb() == 2  # x cells 2 and 4; cell 3 blocks


# ------------------------------------------------------------------------------ sinks, precision
def test_ihide_on_an_io_interface(f: Interface) -> None:
    with pytest.raises(NotASinkError, match=r"ihide is defined for sinks only; .* outputs \['y'\]"):
        ihide("x", f)


def test_count_on_an_io_interface(f: Interface) -> None:
    with pytest.raises(NotASinkError, match=r"count\(\) is for sinks and sources"):
        f.count()


def test_coarsen_a_fixed_cover_variable(mgr: Manager) -> None:
    g = Interface.box_sink(mgr, {"k": FixedCover(0, 1, 8)}, {"k": (0, 0.5)})
    with pytest.raises(PrecisionError, match=r"'k' lives on FixedCover.* fixed precision"):
        coarsen(g, {"k": 2})


def test_coarsen_to_negative_bits(f: Interface) -> None:
    with pytest.raises(PrecisionError, match=r"cannot coarsen 'x' to -1 bits"):
        coarsen(f, {"x": -1})


def test_bitvector_of_wrong_length_for_fixed_cover() -> None:
    with pytest.raises(PrecisionError, match=r"exactly 3 bits, got 2"):
        FixedCover(0, 1, 8).box_of_bits((True, False))


def test_wrong_precision_requests() -> None:
    with pytest.raises(PrecisionError, match=r"has exactly 3 bits, not 4"):
        FixedCover(0, 1, 8).bits_of_point(0.5, 4)
    with pytest.raises(PrecisionError, match=r"dynamic precision: give the number of bits"):
        X.bits_of_point(0.5)
    with pytest.raises(PrecisionError, match=r"precision must be in 0\.\.62 bits, got 63"):
        X.ncells(63)


def test_interface_precision_errors_name_the_variable(mgr: Manager) -> None:
    with pytest.raises(PrecisionError, match=r"variable 'speed': .*dynamic precision"):
        Interface.box_sink(mgr, {"speed": X}, {"speed": (0, 1)})
    with pytest.raises(PrecisionError, match=r"variable 'k': .*exactly 2 bits, not 3"):
        Interface(mgr, {"k": DiscreteSet(4)}, {}, bits={"k": 3})
    with pytest.raises(PrecisionError, match=r"variable 'speed': .*precision must be in 0\.\.62"):
        Interface(mgr, {"speed": X}, {}, bits={"speed": 70})


# ------------------------------------------------------------------------------ spaces
@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda: DynamicCover(1.0, 1.0), r"DynamicCover needs finite lb < ub, got \[1\.0, 1\.0\]"),
        (lambda: DynamicCover(2.0, 1.0), r"DynamicCover needs finite lb < ub"),
        (lambda: DynamicCover(0.0, float("inf")), r"DynamicCover needs finite lb < ub"),
        (lambda: FixedCover(3.0, 1.0, 4), r"FixedCover needs finite lb < ub, got \[3\.0, 1\.0\]"),
        (lambda: FixedCover(0.0, 1.0, 5, periodic=True), r"even number of bins.* got 5"),
        (lambda: FixedCover(0.0, 1.0, 0), r"positive whole number of bins, got 0"),
        (lambda: FixedCover(0.0, 1.0, 2.5), r"positive whole number of bins, got 2\.5"),
        (lambda: EmbeddedGrid(0, 0.0, 1.0), r"positive whole number of points, got 0"),
        (lambda: EmbeddedGrid(3, 1.0, 0.0), r"finite lb <= ub, got \[1\.0, 0\.0\]"),
        (lambda: EmbeddedGrid(3, 1.0, 1.0), r"EmbeddedGrid of 3 points needs lb < ub"),
        (lambda: DiscreteSet(0), r"positive whole size, got 0"),
        (lambda: DiscreteSet(3, (0.0, 1.0)), r"DiscreteSet\(3\) needs 3 values, got 2"),
        (lambda: DiscreteSet(2, (0.5, 0.5)), r"distinct and finite, got \[0\.5, 0\.5\]"),
        (lambda: DiscreteSet(2, (0.0, float("nan"))), r"distinct and finite"),
        (lambda: DiscreteSet(2, ("a", 1.0)), r"values must be numbers"),
    ],
)
def test_space_construction_errors(make, pattern) -> None:
    with pytest.raises(SpaceError, match=pattern):
        make()


def test_errors_are_redax_errors_and_value_errors() -> None:
    for cls in (OutOfDomainError, SpaceError, SignatureMismatchError, CompositionError,
                NotRefinableError, NotASinkError, PrecisionError):
        assert issubclass(cls, RedaxError) and issubclass(cls, ValueError)
