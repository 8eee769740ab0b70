"""Automata over labels: guards, the determinism / completeness check and its messages, the
ready-made sequence, patrol and persistence automata, and their JSON form."""

from __future__ import annotations

import pytest

from redax import Automaton, Guard, SynthesisError, patrol, persistence, sequence


def test_guards_parse_with_precedence_and_print_back() -> None:
    g = Guard.parse("A & !B | ~(C | false) & true")
    assert g.labels == {"A", "B", "C"}
    assert g.holds({"A": True, "B": False, "C": True})
    assert g.holds({"A": False, "B": True, "C": False})
    assert not g.holds({"A": False, "B": True, "C": True})
    assert Guard.parse(str(g)) == g


@pytest.mark.parametrize("text, message", [
    ("A &", "ends where a label was expected"),
    ("A $ B", "unexpected character at position 2"),
    ("(A | B", "missing ')'"),
    ("A B", "unexpected 'B'"),
    ("& A", "'&' where a label was expected"),
])
def test_bad_guards_are_refused_with_where(text: str, message: str) -> None:
    with pytest.raises(SynthesisError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Guard.parse(text)


def test_non_deterministic_and_incomplete_guards_are_named() -> None:
    with pytest.raises(SynthesisError, match=r"state 'a' is not deterministic: guards 'A' "
                                             r"\(to 'a'\) and 'B' \(to 'b'\) both hold at "
                                             r"A=true, B=true"):
        Automaton(["a", "b"], "a", [("a", "A", "a"), ("a", "B", "b"), ("a", "!A & !B", "a"),
                                    ("b", "true", "b")], "reach", ["b"])
    with pytest.raises(SynthesisError, match="state 'b' is incomplete: no guard holds at "
                                             "A=false"):
        Automaton(["a", "b"], "a", [("a", "true", "b"), ("b", "A", "b")], "reach", ["b"])
    # overlapping guards to the same target are deterministic
    Automaton(["a"], "a", [("a", "A", "a"), ("a", "A | !A", "a")], "buchi", ["a"])


@pytest.mark.parametrize("kwargs, message", [
    ({"states": []}, "distinct and not empty"),
    ({"states": ["a", "a"]}, "distinct and not empty"),
    ({"initial": "z"}, "initial state 'z' is not a state"),
    ({"acceptance": "parity"}, "acceptance must be one of"),
    ({"accepting": []}, "at least one accepting state"),
    ({"accepting": ["z"]}, "accepting state 'z'"),
    ({"transitions": [("a", "true", "z")]}, "transition target 'z'"),
])
def test_malformed_automata_are_refused(kwargs, message) -> None:
    args = {"states": ["a"], "initial": "a", "transitions": [("a", "true", "a")],
            "acceptance": "reach", "accepting": ["a"], **kwargs}
    with pytest.raises(SynthesisError, match=message):
        Automaton(**args)


def test_sequence_waits_for_each_region_in_turn_and_traps_on_the_obstacle() -> None:
    aut = sequence(["A", "B"], avoid="O")
    assert aut.acceptance == "reach" and aut.accepting == {"done"}
    v = {"A": False, "B": False, "O": False}
    assert aut.step("to_A", {**v, "B": True}) == "to_A"
    assert aut.step("to_A", {**v, "A": True}) == "to_B"
    assert aut.step("to_B", {**v, "B": True}) == "done"
    assert aut.step("to_B", {**v, "B": True, "O": True}) == "crash"
    assert aut.step("done", {**v, "O": True}) == "done"
    assert aut.step("crash", {**v, "A": True}) == "crash"


def test_patrol_counts_a_lap_after_the_last_region() -> None:
    aut = patrol(["A", "B"], avoid="O")
    assert aut.acceptance == "buchi" and aut.accepting == {"lap"}
    run, q = [], aut.initial
    for labels in ["", "A", "", "B", "", "A", "B", "B", "O", "A"]:
        q = aut.step(q, {lab: lab in labels for lab in aut.labels})
        run.append(q)
    assert run == ["to_A", "to_B", "to_B", "lap", "to_A", "to_B", "lap", "to_A", "crash",
                   "crash"]


def test_persistence_is_in_while_in_the_region() -> None:
    aut = persistence("S")
    assert aut.acceptance == "co-buchi" and aut.accepting == {"in"}
    assert [aut.step("out", {"S": s}) for s in (True, False)] == ["in", "out"]
    assert [aut.step("in", {"S": s}) for s in (True, False)] == ["in", "out"]


def test_json_form_round_trips() -> None:
    for aut in (sequence(["A", "B", "C"], "O"), patrol(["A"]), persistence("S", "O")):
        back = Automaton.from_dict(aut.to_dict())
        assert back.to_dict() == aut.to_dict() and back.table == aut.table
