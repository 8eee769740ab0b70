"""Objectives as deterministic automata over labels (sets of states).

An automaton `A = (Q, q_init, δ, Acc)` reads, at every step, which labels hold at the current
state: a valuation `v ∈ 2^L` of its labels `L`. A transition `(q, g, q')` fires when its guard `g`
(a Boolean combination of labels, written `"A & !O"`, `"A | (B & !C)"`, `"true"`) holds at `v`.
The guards leaving each state must be deterministic and complete: exactly one holds at every
valuation (checked when the automaton is made, with the valuation that breaks it).

A run `x_0 x_1 ...` of the system gives the automaton run `q_0 = δ(q_init, v(x_0))`,
`q_{t+1} = δ(q_t, v(x_{t+1}))`. Acceptance, with `F` the `accepting` states:

- "reach":    some `q_t ∈ F` (reach a final state; a sequence of regions in order);
- "buchi":    `q_t ∈ F` infinitely often (a patrol);
- "co-buchi": eventually `q_t ∈ F` forever (persistence).

`sequence`, `patrol` and `persistence` build the common ones, with an optional label to avoid
(a trap state that is never accepting).

LTL: no parser is offered. Of the translators on PyPI, `ltlf2dfa` handles LTL on finite traces
only (reach-type objectives, no Büchi) and needs the MONA program installed outside pip;
`flloat` (LTLf, last release 2020) is unmaintained; Spot, which translates LTL to deterministic
Büchi / parity automata, is not distributed on PyPI (the name `spot` there is an unrelated 2012
package); `omega` and `tulip` solve GR(1) games and translate no LTL to automata.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from redax.core.types import JSON, JSONObject
from redax.errors import SynthesisError
from redax.files.json_fields import json_list, json_str, json_strings

if TYPE_CHECKING:
    from redax.core.bdd import Manager, Node

ACCEPTANCE = ("reach", "buchi", "co-buchi")
MAX_LABELS = 12
_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>[!~&|()]))")


# ------------------------------------------------------------------------------------ guards
@dataclass(frozen=True)
class Guard:
    """A Boolean combination of labels: `op` is "label", "true", "false", "not", "and", "or"."""

    op: str
    args: tuple[Any, ...] = ()

    @staticmethod
    def parse(text: str) -> Guard:
        """Parse `"A & !(B | C)"` (`!` or `~`, `&`, `|`, parentheses, `true`, `false`)."""
        tokens, pos = [], 0
        text = str(text)
        while pos < len(text.rstrip()):
            m = _TOKEN.match(text, pos)
            if m is None:
                at = len(text) - len(text[pos:].lstrip())
                raise SynthesisError(f"guard {text!r}: unexpected character at position {at}: "
                                     f"{text[at]!r}")
            tokens.append(m.group("name") or m.group("op"))
            pos = m.end()
        parser = _Parser(text, tokens)
        out = parser.disjunction()
        if parser.k != len(tokens):
            raise SynthesisError(f"guard {text!r}: unexpected {tokens[parser.k]!r}")
        return out

    @property
    def labels(self) -> set[str]:
        """The labels the guard reads."""
        if self.op == "label":
            return {self.args[0]}
        return set().union(*(a.labels for a in self.args)) if self.args else set()

    def holds(self, valuation: Mapping[str, bool]) -> bool:
        """The guard's truth value at a valuation of its labels."""
        if self.op == "label":
            return bool(valuation[self.args[0]])
        if self.op in ("true", "false"):
            return self.op == "true"
        if self.op == "not":
            return not self.args[0].holds(valuation)
        vals = (a.holds(valuation) for a in self.args)
        return all(vals) if self.op == "and" else any(vals)

    def node(self, mgr: Manager, labels: Mapping[str, Node]) -> Node:
        """The BDD of the guard, each label replaced by its BDD in `labels`."""
        if self.op == "label":
            return labels[self.args[0]]
        if self.op in ("true", "false"):
            return mgr.true if self.op == "true" else mgr.false
        if self.op == "not":
            return ~self.args[0].node(mgr, labels)
        out = mgr.true if self.op == "and" else mgr.false
        for a in self.args:
            out = (out & a.node(mgr, labels)) if self.op == "and" else (out | a.node(mgr, labels))
        return out

    def __str__(self) -> str:
        if self.op == "label":
            return self.args[0]
        if self.op in ("true", "false"):
            return self.op
        if self.op == "not":
            inner = str(self.args[0])
            return f"!{inner}" if self.args[0].op in ("label", "not") else f"!({inner})"
        sep = " & " if self.op == "and" else " | "
        return sep.join(str(a) if a.op in ("label", "not", "true", "false", self.op) else f"({a})"
                        for a in self.args)


class _Parser:
    """Recursive descent: or := and ('|' and)*, and := not ('&' not)*, not := '!' not | atom."""

    def __init__(self, text: str, tokens: list[str]) -> None:
        self.text, self.tokens, self.k = text, tokens, 0

    def _peek(self) -> str | None:
        return self.tokens[self.k] if self.k < len(self.tokens) else None

    def _binary(self, op: str, symbol: str, sub: Callable[[], Guard]) -> Guard:
        args = [sub()]
        while self._peek() == symbol:
            self.k += 1
            args.append(sub())
        return args[0] if len(args) == 1 else Guard(op, tuple(args))

    def disjunction(self) -> Guard:
        return self._binary("or", "|", self.conjunction)

    def conjunction(self) -> Guard:
        return self._binary("and", "&", self.negation)

    def negation(self) -> Guard:
        if self._peek() in ("!", "~"):
            self.k += 1
            return Guard("not", (self.negation(),))
        return self.atom()

    def atom(self) -> Guard:
        tok = self._peek()
        if tok is None:
            raise SynthesisError(f"guard {self.text!r} ends where a label was expected")
        self.k += 1
        if tok == "(":
            out = self.disjunction()
            if self._peek() != ")":
                raise SynthesisError(f"guard {self.text!r}: missing ')'")
            self.k += 1
            return out
        if tok in ("true", "false"):
            return Guard(tok)
        if tok in "&|)":
            raise SynthesisError(f"guard {self.text!r}: {tok!r} where a label was expected")
        return Guard("label", (tok,))


# ------------------------------------------------------------------------------------ automata
class Automaton:
    """A deterministic, complete automaton over labels (see the module docstring).

    `states`: names, `initial`: one of them, `transitions`: `(source, guard, target)` with the
    guard a string or a `Guard`, `acceptance`: "reach", "buchi" or "co-buchi", `accepting`: the
    final (reach), accepting (Büchi) or persistent (co-Büchi) states.
    """

    def __init__(self, states: Sequence[str], initial: str,
                 transitions: Sequence[tuple[str, str | Guard, str]], acceptance: str,
                 accepting: Sequence[str]) -> None:
        self.states = tuple(str(q) for q in states)
        if not self.states or len(set(self.states)) != len(self.states):
            raise SynthesisError(f"automaton states must be distinct and not empty, got "
                                 f"{list(states)}")
        self.initial = self._known(initial, "initial state")
        if acceptance not in ACCEPTANCE:
            raise SynthesisError(f"acceptance must be one of {ACCEPTANCE}, got {acceptance!r}")
        self.acceptance = acceptance
        self.accepting = frozenset(self._known(q, "accepting state") for q in accepting)
        if not self.accepting:
            raise SynthesisError("an automaton needs at least one accepting state")
        self.transitions = tuple((self._known(s, "transition source"),
                                  g if isinstance(g, Guard) else Guard.parse(g),
                                  self._known(t, "transition target")) for s, g, t in transitions)
        self.labels = tuple(sorted(set().union(*(g.labels for _, g, _ in self.transitions))))
        if len(self.labels) > MAX_LABELS:
            raise SynthesisError(f"the automaton reads {len(self.labels)} labels; at most "
                                 f"{MAX_LABELS} are supported")
        self.table = self._check()

    def _known(self, q: str, role: str) -> str:
        if q not in self.states:
            raise SynthesisError(f"{role} {q!r} is not a state of the automaton "
                                 f"{list(self.states)}")
        return q

    def valuations(self) -> list[dict[str, bool]]:
        """Every valuation of the labels; valuation `c` sets label `k` to bit `k` of `c`."""
        return [{lab: bool((c >> k) & 1) for k, lab in enumerate(self.labels)}
                for c in range(1 << len(self.labels))]

    def _check(self) -> list[list[int]]:
        """`table[q][c]`: the successor index of state q at valuation c (deterministic and
        complete, or a `SynthesisError` naming the state, the guards and the valuation)."""
        table = []
        for q in self.states:
            out = self.transitions_from(q)
            row = []
            for val in self.valuations():
                fired = [(g, t) for g, t in out if g.holds(val)]
                where = ", ".join(f"{lab}={'true' if v else 'false'}" for lab, v in val.items())
                where = where or "any valuation"
                if not fired:
                    raise SynthesisError(f"automaton state {q!r} is incomplete: no guard holds "
                                         f"at {where}")
                if len({t for _, t in fired}) > 1:
                    pair = " and ".join(f"{str(g)!r} (to {t!r})" for g, t in fired[:2])
                    raise SynthesisError(f"automaton state {q!r} is not deterministic: guards "
                                         f"{pair} both hold at {where}")
                row.append(self.states.index(fired[0][1]))
            table.append(row)
        return table

    def transitions_from(self, q: str) -> list[tuple[Guard, str]]:
        """The guarded transitions `(guard, target)` leaving state `q`."""
        return [(g, t) for s, g, t in self.transitions if s == q]

    def index(self, q: str) -> int:
        """The index of state `q` (its value in the automaton's BDD variable)."""
        return self.states.index(self._known(q, "state"))

    def step(self, q: str, valuation: Mapping[str, bool]) -> str:
        """`δ(q, v)`."""
        code = sum(1 << k for k, lab in enumerate(self.labels) if valuation[lab])
        return self.states[self.table[self.index(q)][code]]

    def to_dict(self) -> JSONObject:
        """A JSON-able description (guards as text)."""
        return {"states": [*self.states], "initial": self.initial,
                "transitions": [[s, str(g), t] for s, g, t in self.transitions],
                "acceptance": self.acceptance, "accepting": [*sorted(self.accepting)]}

    @classmethod
    def from_dict(cls, d: Mapping[str, JSON]) -> Automaton:
        """Inverse of `to_dict`."""
        return cls(json_strings(d["states"], "states"), json_str(d["initial"], "initial"),
                   [_transition(t) for t in json_list(d["transitions"], "transitions")],
                   json_str(d["acceptance"], "acceptance"),
                   json_strings(d["accepting"], "accepting"))

    def __repr__(self) -> str:
        return (f"Automaton({len(self.states)} states, labels {list(self.labels)}, "
                f"{self.acceptance} {sorted(self.accepting)})")


def _transition(t: JSON) -> tuple[str, str, str]:
    """A saved transition `[source, guard, target]`."""
    source, guard, target = json_strings(t, "a transition")
    return source, guard, target


def _guarded(region: str, avoid: str | None) -> tuple[str, str]:
    """Guards 'region and not avoid' / 'neither region nor avoid'."""
    if avoid is None:
        return region, f"!{region}"
    return f"{region} & !{avoid}", f"!{region} & !{avoid}"


def _trap(avoid: str | None, sources: Sequence[str]) -> tuple[list[str], list]:
    """The absorbing `crash` state entered from `sources` on `avoid` (none without `avoid`)."""
    if avoid is None:
        return [], []
    return ["crash"], [(q, avoid, "crash") for q in sources] + [("crash", "true", "crash")]


def sequence(regions: Sequence[str], avoid: str | None = None) -> Automaton:
    """Visit `regions` in order (reach acceptance), never meeting `avoid`: states `to_<R>`
    waiting for region R, the final `done`, and `crash`."""
    regions = list(regions)
    if not regions:
        raise SynthesisError("a sequence needs at least one region")
    states = [f"to_{r}" for r in regions] + ["done"]
    transitions: list = [("done", "true", "done")]
    for k, r in enumerate(regions):
        hit, miss = _guarded(r, avoid)
        transitions += [(states[k], hit, states[k + 1]), (states[k], miss, states[k])]
    crash, trapped = _trap(avoid, states[:-1])
    return Automaton(states + crash, states[0], transitions + trapped, "reach", ["done"])


def patrol(regions: Sequence[str], avoid: str | None = None) -> Automaton:
    """Visit `regions` cyclically, forever (Büchi), never meeting `avoid`: states `to_<R>`,
    `lap` (entered when the last region completes a lap, accepting; it then waits for the
    first region again) and `crash`."""
    regions = list(regions)
    if len(regions) < 1:
        raise SynthesisError("a patrol needs at least one region")
    states = [f"to_{r}" for r in regions] + ["lap"]
    transitions: list = []
    for k, r in enumerate(regions):
        hit, miss = _guarded(r, avoid)
        transitions += [(states[k], hit, states[k + 1]), (states[k], miss, states[k])]
    hit, miss = _guarded(regions[0], avoid)
    transitions += [("lap", hit, states[1] if len(regions) > 1 else "lap"),
                    ("lap", miss, states[0])]
    crash, trapped = _trap(avoid, states)
    return Automaton(states + crash, states[0], transitions + trapped, "buchi", ["lap"])


def persistence(region: str, avoid: str | None = None) -> Automaton:
    """Eventually stay in `region` forever (co-Büchi), never meeting `avoid`: states `out`,
    `in` (the current state is in the region; persistent) and `crash`."""
    hit, miss = _guarded(region, avoid)
    states = ["out", "in"]
    transitions: list = [(q, hit, "in") for q in states] + [(q, miss, "out") for q in states]
    crash, trapped = _trap(avoid, states)
    return Automaton(states + crash, "out", transitions + trapped, "co-buchi", ["in"])

