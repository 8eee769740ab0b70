"""The product of the dynamics with an automaton over labels: one more interface.

The automaton state is a discrete variable `q` on `DiscreteSet(|Q|)` with its next copy `q_next`.
The automaton is the interface

    D(q, x+) -> q+ :   q+ = δ(q, v(x+)),   v(x+) = the labels that hold at the next state,

and the product dynamics are `comp(F, D)`: `D` reads the next states the components of `F`
produce. `DecompCPre` over `[F_1, ..., F_n, D]` keeps the predecessor decomposed (`D` is
eliminated first, then the components, as always), `ControlPre` composes `F` with `D`. A run
starts in `(x_0, δ(q_init, v(x_0)))`: `initial_node` is that relation, `project` the system states
whose start lies in a product set.

A label is a sink over (some of) the states, or a box of them (the cells inside it: reaching a
label cell means being in the box). Obstacles want every cell that meets the closed box:
`obstacle` builds that conservatively (see there).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from redax.core.bdd import Manager, Node
from redax.core.interface import NEXT, Interface
from redax.core.ops import compose
from redax.core.spaces import Box, DiscreteSet, Space
from redax.errors import SignatureMismatchError, SynthesisError, UnknownVariableError
from redax.synthesis.automaton import Automaton
from redax.synthesis.predecessors import ControlPre, DecompCPre, Predecessor

Label = Interface | Mapping[str, Box]


def obstacle(mgr: Manager, states: Mapping[str, Space], box: Mapping[str, Box],
             bits: Mapping[str, int]) -> Interface:
    """Every cell meeting the closed `box`, conservatively: the cells meeting the box widened by
    one cell on each side (clipped to the spaces), so a cell touching the box only at its
    boundary is in, whatever the rounding. (Until `Interface` builds closed boxes itself.)"""
    spaces = {x: states[x] for x in box}
    wide = {}
    for x, (lo, hi) in box.items():
        space, n = spaces[x], bits[x]
        width = float(space.cell_bounds(0, n)[1] - space.cell_bounds(0, n)[0])
        wide[x] = (lo - width, hi + width)
    return Interface.box_sink(mgr, spaces, wide, {x: bits[x] for x in box}, clip=True)


def label_sets(pre: Predecessor, labels: Mapping[str, Label]) -> dict[str, Interface]:
    """Each label as a sink over (some of) the states of `pre` (a box: the cells inside it)."""
    out = {}
    for name, lab in labels.items():
        if isinstance(lab, Interface):
            if not lab.is_sink:
                raise SynthesisError(f"label {name!r} must be a sink over the states, got {lab}")
            extra = sorted(set(lab.inputs) - set(pre.state_names))
            if extra:
                raise UnknownVariableError(f"label {name!r} reads {extra}, which are not states "
                                           f"{pre.state_names}")
            for x, s in lab.inputs.items():
                if s != pre.state_spaces[x]:
                    raise SignatureMismatchError(f"label {name!r}: state {x!r} lives on {s!r}, "
                                                 f"not on {pre.state_spaces[x]!r}")
            out[name] = lab
        else:
            box = dict(lab)
            unknown = sorted(set(box) - set(pre.state_names))
            if unknown:
                raise UnknownVariableError(f"label {name!r} boxes {unknown}, which are not "
                                           f"states {pre.state_names}")
            out[name] = Interface.box_sink(pre.mgr, {x: pre.state_spaces[x] for x in box}, box,
                                           {x: pre.prec[x] for x in box}, inner=True)
    return out


def automaton_space(automaton: Automaton) -> DiscreteSet:
    """The space of the automaton-state variable: `DiscreteSet(|Q|)`."""
    return DiscreteSet(len(automaton.states))


def declare_automaton(mgr: Manager, automaton: Automaton, var: str = "q") -> None:
    """Register `var` and `var_next` and declare their bits interleaved (call it before the
    dynamics' variables to put the automaton state at the top of the order)."""
    space = automaton_space(automaton)
    mgr.register(var, space)
    mgr.register(var + NEXT, space)
    if mgr.declared_bits(var) < (space.num_bits or 0):
        mgr.declare(var, var + NEXT, bits=space.num_bits)


def _state_node(mgr: Manager, space: DiscreteSet, var: str, k: int) -> Node:
    return space.point_bdd(mgr, var, float(k))


def initial_node(mgr: Manager, automaton: Automaton, labels: Mapping[str, Node], var: str
                 ) -> Node:
    """BDD over (x, q) of `q = δ(q_init, v(x))`, with `labels` the label BDDs over x."""
    space = automaton_space(automaton)
    out = mgr.false
    for g, t in automaton.transitions_from(automaton.initial):
        out |= g.node(mgr, labels) & _state_node(mgr, space, var, automaton.index(t))
    return out


def automaton_interface(pre: Predecessor, automaton: Automaton, labels: Mapping[str, Interface],
                        var: str = "q") -> Interface:
    """`D(q, x+) -> q+` with `q+ = δ(q, v(x+))` (the labels renamed to the next states)."""
    mgr = pre.mgr
    declare_automaton(mgr, automaton, var)
    space = automaton_space(automaton)
    missing = sorted(set(automaton.labels) - set(labels))
    if missing:
        raise UnknownVariableError(f"the automaton reads labels {missing}, which are not given "
                                   f"(labels: {sorted(labels)})")
    nxt = dict(pre.states)
    nodes = {n: pre.rename_to_next(labels[n].pred) for n in automaton.labels}
    pred = mgr.false
    for s, g, t in automaton.transitions:
        pred |= (_state_node(mgr, space, var, automaton.index(s)) & g.node(mgr, nodes)
                 & _state_node(mgr, space, var + NEXT, automaton.index(t)))
    read = sorted({x for n in automaton.labels for x in labels[n].inputs},
                  key=pre.state_names.index)
    inputs = {var: space, **{nxt[x]: pre.state_spaces[x] for x in read}}
    bits = {nxt[x]: max(labels[n].prec.get(x, 0) for n in automaton.labels) for x in read}
    return Interface(mgr, inputs, {var + NEXT: space}, pred, bits=bits,
                     meta={"automaton": automaton.to_dict()})


class Product:
    """The product of the dynamics of `pre` with `automaton` over `labels` (see the module).

    Attributes: `system` (the predecessor of the dynamics), `automaton`, `var`, `space`,
    `labels` (name -> sink), `interface` (D) and `pre` (the product predecessor over the
    states of `system` and `var`).
    """

    def __init__(self, pre: Predecessor, automaton: Automaton, labels: Mapping[str, Label],
                 var: str = "q") -> None:
        if var in pre.state_names or var in pre.control:
            raise SynthesisError(f"the automaton variable {var!r} is already a state or control")
        self.system, self.automaton, self.var = pre, automaton, var
        self.space = automaton_space(automaton)
        self.labels = label_sets(pre, labels)
        self.interface = automaton_interface(pre, automaton, self.labels, var)
        self.pre = _product_pre(pre, self.interface, (var, var + NEXT))

    @property
    def mgr(self) -> Manager:
        return self.system.mgr

    def states_of(self, names: Iterable[str]) -> Interface:
        """The sink of the (valid) product states whose automaton state is in `names`."""
        pred = self.mgr.false
        for q in names:
            pred |= _state_node(self.mgr, self.space, self.var, self.automaton.index(q))
        full = Interface.sink(self.mgr, self.pre.state_spaces, pred,
                              {x: self.pre.prec[x] for x in self.pre.state_names})
        return Interface.sink(self.mgr, full.inputs, pred & full.valid(), full.prec)

    def accepting(self) -> Interface:
        """The product states whose automaton state is accepting."""
        return self.states_of(sorted(self.automaton.accepting))

    def initial_node(self) -> Node:
        """BDD over (x, q) of the product states a run starts in: `q = δ(q_init, v(x))`."""
        return initial_node(self.mgr, self.automaton, {n: s.pred for n, s in self.labels.items()},
                            self.var)

    def project(self, z: Node) -> Interface:
        """The system states whose start `(x, δ(q_init, v(x)))` lies in the product set `z`."""
        mgr = self.mgr
        node = mgr.exist(mgr.bits(self.var), z & self.initial_node())
        return Interface.sink(mgr, self.system.state_spaces, node,
                              {x: self.system.prec[x] for x in self.system.state_names})


def _product_pre(pre: Predecessor, d: Interface, pair: tuple[str, str]) -> Predecessor:
    """The predecessor of `comp(F, D)`; a decomposed one stays decomposed, `D` eliminated first."""
    if isinstance(pre, DecompCPre):
        index = {id(c): k for k, c in enumerate(pre.components)}
        order = [len(pre.components), *(index[id(c)] for c in pre.order)]
        return DecompCPre([*pre.components, d], [*pre.states, pair], pre.control,
                          elim_order=order)
    if isinstance(pre, ControlPre):
        return ControlPre(compose(pre.f, d), [*pre.states, pair], pre.control)
    raise SynthesisError(f"a product needs an exact predecessor (ControlPre or DecompCPre), got "
                         f"{type(pre).__name__}")
