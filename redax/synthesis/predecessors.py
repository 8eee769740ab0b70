"""Robust controlled predecessors (paper, sections 2, 3.2 and 6).

For dynamics `F(x ∪ u, x+ ∪ w)` (w: internal outputs) and a sink `Z(x)`, with `Z'` = Z renamed
x -> x+:

    pairs(Z) = ohide(x+ ∪ w, comp(F, Z')) = nb F & A x+ w. (F => Z')      (state-input pairs)
    cpre(Z)  = ihide(u, pairs(Z))         = E u. pairs(Z)

`ControlPre` evaluates this on a monolithic `F` as `nb F & ~E x+ w. (F & ~Z')` (one relational
product; `nb F` is computed once). `DecompCPre` never builds the composition of its components:
starting from `G = Z'` it eliminates one component `F_k` at a time, downstream ones first,

    G <- ohide(o_k, comp(F_k, G)) = nb F_k & A o_k. (F_k => G)

which is exactly the monolithic predicate, because `comp` is associative and no two components
share an output.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from redax.core.bdd import Manager, Node, bit_name
from redax.core.interface import Interface
from redax.core.ops import coarsen, topological
from redax.core.spaces import Space
from redax.core.types import JSON, JSONObject
from redax.errors import (
    SignatureMismatchError,
    SynthesisError,
    UnknownVariableError,
)

StatePairs = Sequence[tuple[str, str]]


class Predecessor:
    """What every controlled predecessor offers (games and controllers rely on nothing else).

    Attributes: `mgr`, `states` (list of `(x, x_next)`), `control` (list of input names),
    `state_spaces`, `control_spaces` (name -> space), `prec` (name -> bits at which the dynamics
    read each state and control variable), and `last_coarsened`: whether the last `pairs_node`
    used coarsened dynamics or a coarsened Z (always False for an exact predecessor; games put
    it in their trace). Methods: the BDD-level `pairs_node`, `pre_node`, `nonblocking_node`;
    the hooks games call, `on_fixed_point`, `progress_state`, `restore_progress`; `coarsened`;
    and the interface-level `__call__` and `pairs`.
    """

    mgr: Manager
    states: list[tuple[str, str]]
    control: list[str]
    state_spaces: dict[str, Space]
    control_spaces: dict[str, Space]
    prec: dict[str, int]
    last_coarsened: bool = False

    # ------------------------------------------------------------------ BDD level
    def pairs_node(self, z: Node) -> Node:
        """BDD over (x, u) of `pairs(Z)` for a BDD `z` over the current-state bits."""
        raise NotImplementedError

    def pre_node(self, z: Node) -> Node:
        """BDD over x of `cpre(Z) = E u. pairs(Z)`."""
        return self.mgr.exist(self.control_bits, self.pairs_node(z))

    def nonblocking_node(self) -> Node:
        """BDD over (x, u) of the non-blocking state-input pairs `nb F = pairs(true)`."""
        return self.pairs_node(self.mgr.true)

    def on_fixed_point(self) -> bool:
        """Called when a game stalls; a predecessor with finer levels switches and says True."""
        return False

    def progress_state(self) -> JSONObject:
        """What a game checkpoint keeps of this predecessor's own progress (JSON values, e.g.
        a coarsening level); `{}` when it has none."""
        return {}

    def restore_progress(self, state: Mapping[str, JSON]) -> None:
        """Take back a `progress_state()` saved in a checkpoint."""
        if state:
            raise SynthesisError(f"the checkpoint was written by a predecessor with progress "
                                 f"{dict(state)}; this {type(self).__name__} keeps none")

    def coarsened(self, bits: Mapping[str, int]) -> Predecessor:
        """The same predecessor over dynamics coarsened to `bits` per state (x and x+)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ interfaces
    @property
    def state_names(self) -> list[str]:
        return [x for x, _ in self.states]

    @property
    def next_names(self) -> list[str]:
        return [xn for _, xn in self.states]

    @property
    def control_bits(self) -> list[str]:
        return self.mgr.bits_of(self.control)

    def rename_to_next(self, z: Node) -> Node:
        """`Z'`: the bits of each x renamed to the bits of its x+."""
        mgr = self.mgr
        bitmap: dict[str, str] = {}
        for x, xn in self.states:
            n = mgr.declared_bits(x)
            mgr.ensure_bits(xn, n)
            bitmap.update({bit_name(x, k): bit_name(xn, k) for k in range(n)})
        return mgr.let(bitmap, z)

    def sink_node(self, z: Interface) -> Node:
        """The predicate of a sink over (a subset of) the states, checked."""
        if z.mgr is not self.mgr:
            raise SignatureMismatchError(f"{z} lives in another manager than the dynamics")
        if not z.is_sink:
            raise SynthesisError(f"{z} is not a sink: predecessors take sets of states")
        extra = sorted(set(z.inputs) - set(self.state_names))
        if extra:
            raise UnknownVariableError(
                f"the sink reads {extra}, which are not states {self.state_names}"
            )
        for x in z.inputs:
            if z.inputs[x] != self.state_spaces[x]:
                raise SignatureMismatchError(
                    f"state {x!r} lives on {self.state_spaces[x]!r} in the dynamics but on "
                    f"{z.inputs[x]!r} in {z}"
                )
        return z.pred

    def _result(self, node: Node, z: Interface, with_inputs: bool) -> Interface:
        prec = {x: max(self.prec[x], z.prec.get(x, 0)) for x in self.state_names}
        inputs: dict[str, Space] = dict(self.state_spaces)
        if with_inputs:
            inputs.update(self.control_spaces)
            prec.update({u: self.prec[u] for u in self.control})
        return Interface.from_checked(self.mgr, inputs, {}, node, prec)

    def __call__(self, z: Interface) -> Interface:
        """`cpre(Z)`: the sink over x of states with an input that robustly leads into Z."""
        return self._result(self.pre_node(self.sink_node(z)), z, with_inputs=False)

    def pairs(self, z: Interface) -> Interface:
        """`pairs(Z)`: the sink over (x, u) of pairs that are non-blocking and robustly enter Z."""
        return self._result(self.pairs_node(self.sink_node(z)), z, with_inputs=True)


def _validate(inputs: Mapping[str, Space], outputs: Mapping[str, Space], states: StatePairs,
              control: Sequence[str], what: str) -> tuple[list[tuple[str, str]], list[str]]:
    """Check the state / control pairing against a signature; return them as lists."""
    pairs = [tuple(p) for p in states]
    control = [control] if isinstance(control, str) else list(control)
    for p in pairs:
        if len(p) != 2:
            raise SynthesisError(f"states must be (x, x_next) pairs, got {p!r}")
    states = [(x, xn) for x, xn in pairs]
    if not states:
        raise SynthesisError("a predecessor needs at least one (x, x_next) state pair")
    names = [n for p in states for n in p]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SynthesisError(f"state names {dup} appear in more than one role / pair")
    for x, xn in states:
        if x not in inputs:
            raise UnknownVariableError(f"state {x!r} is not an input of {what} "
                                       f"(inputs {sorted(inputs)})")
        if xn not in outputs:
            if xn in inputs:
                raise SynthesisError(f"next state {xn!r} is an input of {what}, not an output")
            raise UnknownVariableError(f"next state {xn!r} is not an output of {what} "
                                       f"(outputs {sorted(outputs)})")
        if inputs[x] != outputs[xn]:
            raise SignatureMismatchError(
                f"state {x!r} lives on {inputs[x]!r} but its next state {xn!r} on {outputs[xn]!r}"
            )
    for u in control:
        if u in names:
            raise SynthesisError(f"control {u!r} is also a state variable")
        if u not in inputs:
            raise UnknownVariableError(f"control {u!r} is not an input of {what} "
                                       f"(inputs {sorted(inputs)})")
    if len(set(control)) < len(control):
        raise SynthesisError(f"control names repeat: {control}")
    free = sorted(set(inputs) - {x for x, _ in states} - set(control))
    if free:
        raise SynthesisError(
            f"inputs {free} of {what} are neither states nor controls; hide or fix them first"
        )
    return states, control


class ControlPre(Predecessor):
    """The controlled predecessor of a monolithic interface `F(x ∪ u, x+ ∪ w)`.

    `cpre(Z) = E u. (nb F & ~E x+ w. (F & ~Z'))`; every output of F is hidden (outputs that are
    not next states are internal signals of the dynamics).
    """

    def __init__(self, f: Interface, states: StatePairs, control: Sequence[str]) -> None:
        self.states, self.control = _validate(f.inputs, f.outputs, states, control, repr(f))
        self.f = f
        self.mgr = f.mgr
        self.state_spaces = {x: f.inputs[x] for x, _ in self.states}
        self.control_spaces = {u: f.inputs[u] for u in self.control}
        self.prec = {v: f.prec[v] for v in (*self.state_spaces, *self.control)}
        self._nb = self.mgr.exist(self.mgr.bits_of(f.outputs), f.pred)

    def pairs_node(self, z: Node) -> Node:
        mgr = self.mgr
        zn = self.rename_to_next(z)
        escape = mgr.and_exists(self.f.pred, ~zn, mgr.bits_of(self.f.outputs))
        return self._nb & ~escape

    def nonblocking_node(self) -> Node:
        return self._nb

    def coarsened(self, bits: Mapping[str, int]) -> ControlPre:
        return ControlPre(coarsen(self.f, _pair_bits(self.f, self.states, bits)), self.states,
                          self.control)


def _pair_bits(f: Interface, states: StatePairs, bits: Mapping[str, int]) -> dict[str, int]:
    """Coarsening request for one interface: a state's bits apply to x and to x+ where present."""
    unknown = sorted(set(bits) - {x for x, _ in states})
    if unknown:
        raise UnknownVariableError(f"coarsening names {unknown}, which are not states")
    out: dict[str, int] = {}
    for x, xn in states:
        if x in bits:
            for v in (x, xn):
                if v in f.vars and f.vars[v].dynamic:
                    out[v] = bits[x]
    return out


class DecompCPre(Predecessor):
    """The decomposed controlled predecessor over an acyclic set of component interfaces.

    `elim_order` (components or their indices) must list every component after all components
    it feeds (a reverse topological order). The default is greedy: among the components whose
    consumers are all eliminated, take the one whose next states are read as current states by
    the most other components (so shared states like a heading are replaced first; on the
    Dubins system this order is ~35x faster than the worst one), ties to the later component.
    """

    def __init__(self, components: Sequence[Interface], states: StatePairs,
                 control: Sequence[str], elim_order: Sequence[Interface | int] | None = None
                 ) -> None:
        comps = list(components)
        if not comps:
            raise SynthesisError("DecompCPre needs at least one component")
        for c in comps[1:]:
            if c.mgr is not comps[0].mgr:
                raise SignatureMismatchError(f"components {comps[0]} and {c} use different "
                                             "managers")
        topological(comps)  # refuses shared outputs and feedback
        outputs: dict[str, Space] = {}
        inputs: dict[str, Space] = {}
        for c in comps:
            outputs.update(c.outputs)
        for c in comps:
            for v, s in c.inputs.items():
                if v in outputs:
                    if outputs[v] != s:
                        raise SignatureMismatchError(
                            f"{v!r} is produced on {outputs[v]!r} but read on {s!r} by {c}"
                        )
                elif inputs.setdefault(v, s) != s:
                    raise SignatureMismatchError(f"input {v!r} is read on two spaces")
        self.states, self.control = _validate(inputs, outputs, states, control,
                                              "the components")
        self.mgr = comps[0].mgr
        self.components = comps
        self.order = self._order(comps, elim_order, dict(self.states))
        self.state_spaces = {x: inputs[x] for x, _ in self.states}
        self.control_spaces = {u: inputs[u] for u in self.control}
        self.prec = {v: max(c.prec.get(v, 0) for c in comps)
                     for v in (*self.state_spaces, *self.control)}
        mgr = self.mgr
        self._steps = [(c.pred, mgr.exist(mgr.bits_of(c.outputs), c.pred),
                        mgr.bits_of(c.outputs)) for c in self.order]
        self._nb: Node | None = None

    @staticmethod
    def _order(comps: list[Interface], elim_order: Sequence[Interface | int] | None,
               pairs: Mapping[str, str]) -> list[Interface]:
        if elim_order is None:
            return _default_order(comps, pairs)
        order: list[Interface] = []
        for e in elim_order:
            if isinstance(e, int):
                if not 0 <= e < len(comps):
                    raise SynthesisError(f"elimination order index {e} is out of range")
                e = comps[e]
            matches = [c for c in comps if c is e]
            if not matches:
                raise SynthesisError(f"{e} in the elimination order is not a component")
            order.append(matches[0])
        if len(order) != len(comps) or len({id(c) for c in order}) != len(comps):
            raise SynthesisError("the elimination order must list every component exactly once")
        for k, c in enumerate(order):
            later = order[k + 1:]
            for d in later:
                fed = sorted(set(c.outputs) & set(d.inputs))
                if fed:
                    raise SynthesisError(
                        f"invalid elimination order: {c} feeds {fed} to {d}, which must be "
                        "eliminated first (use a reverse topological order)"
                    )
        return order

    def pairs_node(self, z: Node) -> Node:
        mgr = self.mgr
        g = self.rename_to_next(z)
        for pred, nb, obits in self._steps:
            g = nb & ~mgr.and_exists(pred, ~g, obits)
        return g

    def nonblocking_node(self) -> Node:
        if self._nb is None:
            self._nb = self.pairs_node(self.mgr.true)
        return self._nb

    def coarsened(self, bits: Mapping[str, int]) -> DecompCPre:
        comps = [coarsen(c, _pair_bits(c, self.states, bits)) for c in self.components]
        index = {id(c): k for k, c in enumerate(self.components)}
        order = [index[id(c)] for c in self.order]
        return DecompCPre(comps, self.states, self.control, elim_order=order)


def _default_order(comps: list[Interface], pairs: Mapping[str, str]) -> list[Interface]:
    """Greedy reverse topological order (see `DecompCPre`)."""
    current = {xn: x for x, xn in pairs.items()}

    def score(k: int) -> int:
        reads = {current[o] for o in comps[k].outputs if o in current}
        return sum(1 for j, c in enumerate(comps) if j != k and reads & set(c.inputs))

    left = list(range(len(comps)))
    order: list[Interface] = []
    while left:
        ready = [k for k in left if not any(set(comps[k].outputs) & set(comps[j].inputs)
                                            for j in left if j != k)]
        best = max(ready, key=lambda k: (score(k), k))
        order.append(comps[best])
        left.remove(best)
    return order
