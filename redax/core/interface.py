"""Relational interfaces: one predicate over named, typed inputs and outputs.

An interface `F(i, o)` accepts an input assignment when some output satisfies it: `nb(F) = Eo. F`.
Blocking inputs are errors; output non-determinism is adversarial. A sink has no outputs (a set of
inputs), a source no inputs. `false` blocks everywhere and is the bottom of the abstraction order.

An interface holds valid codes only: every constructor conjoins its predicate with the valid
codes of its variables (`valid()`: unused codes of a `FixedCover`, `EmbeddedGrid` or `DiscreteSet`
are excluded), and the operators keep that (existential hiding, conjunction and the refinement
of valid operands are valid again), so sets compare and count without masking.

Each variable is held at a precision: a prefix of its bit-vector (dynamic covers) or all of its
bits (fixed spaces). A predicate that does not read a variable's low bits is the union of the finer
cells, so interfaces of different precisions over one manager mix freely.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Self

from redax.core import ops
from redax.core.bdd import Manager, Node, bit_name
from redax.core.spaces import Box, Space
from redax.core.types import JSON, JSONObject
from redax.errors import (
    NotASinkError,
    PrecisionError,
    SignatureMismatchError,
    UnknownVariableError,
)

NEXT = "_next"
"""Suffix of a state's next-state copy: `x` -> `x_next`."""


def _precision(name: str, space: Space, nbits: int | None) -> int:
    """`space.resolve_bits(nbits)`, with the variable's name in the error message."""
    try:
        return space.resolve_bits(nbits)
    except PrecisionError as exc:
        raise PrecisionError(f"variable {name!r}: {exc}") from None


class Interface:
    """A predicate `pred & valid()` over the bits of `inputs` and `outputs` of manager `mgr`.

    `bits` gives the precision of dynamic-cover variables; where it is missing, it is read off the
    predicate's support (the deepest bit the predicate depends on). Fixed spaces use their own.
    """

    __slots__ = ("mgr", "inputs", "outputs", "pred", "prec", "meta")

    def __init__(
        self,
        mgr: Manager,
        inputs: Mapping[str, Space] | None = None,
        outputs: Mapping[str, Space] | None = None,
        pred: Node | None = None,
        bits: Mapping[str, int] | None = None,
        meta: Mapping[str, JSON] | None = None,
    ) -> None:
        inputs = dict(inputs or {})
        outputs = dict(outputs or {})
        both = set(inputs) & set(outputs)
        if both:
            raise SignatureMismatchError(f"variables {sorted(both)} are both inputs and outputs")
        for name, space in {**inputs, **outputs}.items():
            mgr.register(name, space)
        pred = mgr.true if pred is None else pred
        bits = dict(bits or {})
        unknown = set(bits) - set(inputs) - set(outputs)
        if unknown:
            raise UnknownVariableError(
                f"precision given for {sorted(unknown)}, which are not variables of the interface"
            )
        depth = mgr.precision(pred)
        for var, d in depth.items():
            if var not in inputs and var not in outputs:
                raise UnknownVariableError(
                    f"the predicate depends on bit {bit_name(var, d - 1)!r} of {var!r}, which is "
                    f"not in the signature (inputs {sorted(inputs)}, outputs {sorted(outputs)})"
                )
        prec: dict[str, int] = {}
        for name, space in {**inputs, **outputs}.items():
            if space.num_bits is not None:
                prec[name] = _precision(name, space, bits.get(name))
            else:
                prec[name] = _precision(name, space, max(bits.get(name, 0), depth.get(name, 0)))
            if prec[name] < depth.get(name, 0):
                raise UnknownVariableError(
                    f"the predicate reads bit {depth[name] - 1} of {name!r}, beyond its "
                    f"{prec[name]}-bit precision"
                )
            mgr.ensure_bits(name, prec[name])
        self.mgr = mgr
        self.inputs = inputs
        self.outputs = outputs
        self.prec = prec
        self.pred = pred & self.valid()
        self.meta: JSONObject = dict(meta or {})

    @classmethod
    def from_checked(cls, mgr: Manager, inputs: Mapping[str, Space],
                     outputs: Mapping[str, Space], pred: Node, prec: Mapping[str, int],
                     meta: Mapping[str, JSON] | None = None) -> Self:
        """An interface from parts the caller has already checked, in O(1) BDD work.

        For results of operators on valid interfaces: the caller vouches that inputs and outputs
        are disjoint and registered in `mgr`, that `pred` reads only their bits, below `prec`,
        and holds valid codes only (`pred == pred & valid()`). Nothing is checked or conjoined;
        use the constructor for anything else.
        """
        obj = cls.__new__(cls)
        obj.mgr, obj.inputs, obj.outputs, obj.pred = mgr, dict(inputs), dict(outputs), pred
        obj.prec = {v: prec[v] for v in (*inputs, *outputs)}
        obj.meta = dict(meta or {})
        return obj

    # ---------------------------------------------------------------- constructors
    @classmethod
    def sink(cls, mgr: Manager, inputs: Mapping[str, Space], pred: Node | None = None,
             bits: Mapping[str, int] | None = None) -> Interface:
        """A sink `(i, {})`: the set of valid input cells where `pred` holds (all by default)."""
        return cls(mgr, inputs, {}, pred, bits)

    @classmethod
    def source(cls, mgr: Manager, outputs: Mapping[str, Space], pred: Node | None = None,
               bits: Mapping[str, int] | None = None) -> Interface:
        """A source `({}, o)`: the set of valid output cells where `pred` holds."""
        return cls(mgr, {}, outputs, pred, bits)

    @staticmethod
    def box_pred(mgr: Manager, spaces: Mapping[str, Space], box: Mapping[str, Box],
                 bits: Mapping[str, int] | None = None, inner: bool = False,
                 clip: bool = False, closed: bool = False) -> Node:
        """Conjunction over the variables of `box` of their interval BDDs, by `Space.box_bdd`'s
        rule: the cells holding a point of the box (default), whose closed box meets it
        (`closed`), or that lie inside it (`inner`). Unnamed variables are free (any code)."""
        bits = bits or {}
        unknown = set(box) - set(spaces)
        if unknown:
            raise UnknownVariableError(f"box names {sorted(unknown)}, not in {sorted(spaces)}")
        pred = mgr.true
        for name, interval in box.items():
            space = spaces[name]
            mgr.register(name, space)
            n = _precision(name, space, bits.get(name))
            mgr.ensure_bits(name, n)
            pred &= space.box_bdd(mgr, name, interval, n, inner=inner, clip=clip, closed=closed)
        return pred

    @classmethod
    def box_sink(cls, mgr: Manager, inputs: Mapping[str, Space], box: Mapping[str, Box],
                 bits: Mapping[str, int] | None = None, inner: bool = False,
                 clip: bool = False, closed: bool = False) -> Interface:
        """The sink of the valid cells holding a point of a box (half-open cells), whose closed
        box meets it (`closed`: for obstacles and unsafe sets), or inside it (`inner`: for
        targets); unnamed variables are free."""
        pred = cls.box_pred(mgr, inputs, box, bits, inner, clip, closed)
        return cls(mgr, inputs, {}, pred, _full_bits(inputs, bits))

    @classmethod
    def box_source(cls, mgr: Manager, outputs: Mapping[str, Space], box: Mapping[str, Box],
                   bits: Mapping[str, int] | None = None, clip: bool = False) -> Interface:
        """The source of the valid cells holding a point of a box (half-open cells)."""
        pred = cls.box_pred(mgr, outputs, box, bits, False, clip)
        return cls(mgr, {}, outputs, pred, _full_bits(outputs, bits))

    @classmethod
    def io_box(cls, mgr: Manager, inputs: Mapping[str, Space], outputs: Mapping[str, Space],
               in_box: Mapping[str, Box], out_box: Mapping[str, Box],
               bits: Mapping[str, int] | None = None) -> Interface:
        """The sample `I & O`: the input cells inside `in_box` go to the output cells holding a
        point of `out_box` (an under-approximated input box keeps the sample sound)."""
        i = cls.box_pred(mgr, inputs, in_box, bits, inner=True)
        o = cls.box_pred(mgr, outputs, out_box, bits, inner=False)
        return cls(mgr, inputs, outputs, i & o, _full_bits({**inputs, **outputs}, bits))

    # ---------------------------------------------------------------- signature
    @property
    def vars(self) -> dict[str, Space]:
        return {**self.inputs, **self.outputs}

    @property
    def is_sink(self) -> bool:
        return not self.outputs

    @property
    def is_source(self) -> bool:
        return not self.inputs

    def bits_of(self, names: Iterable[str]) -> list[str]:
        """The bits of `names` at this interface's precision."""
        out: list[str] = []
        for n in names:
            if n not in self.prec:
                raise UnknownVariableError(f"{n!r} is not a variable of {self}")
            out.extend(self.mgr.bits(n, self.prec[n]))
        return out

    @property
    def input_bits(self) -> list[str]:
        return self.bits_of(self.inputs)

    @property
    def output_bits(self) -> list[str]:
        return self.bits_of(self.outputs)

    def valid(self, names: Iterable[str] | None = None) -> Node:
        """BDD of the valid codes (inside each space) of `names` (default: all variables)."""
        out = self.mgr.true
        for n in self.vars if names is None else names:
            out &= self.vars[n].space_bdd(self.mgr, n, self.prec[n])
        return out

    # ---------------------------------------------------------------- semantics
    def nb(self) -> Interface:
        """The sink of non-blocking inputs `Eo. F`."""
        return ops.nonblock(self)

    def count_nb(self) -> int:
        """Number of non-blocking input cells, in this interface's own grid."""
        nb = self.mgr.exist(self.mgr.bits_of(self.outputs), self.pred)
        return self.mgr.count(nb & self.valid(self.inputs), len(self.input_bits))

    def count(self) -> int:
        """Number of elements of a sink (or a source), in this interface's own grid."""
        if self.inputs and self.outputs:
            raise NotASinkError(f"count() is for sinks and sources; {self} has inputs and outputs "
                                "(use count_nb)")
        names = list(self.vars)
        return self.mgr.count(self.pred & self.valid(names), len(self.bits_of(names)))

    @property
    def nodes(self) -> int:
        """BDD nodes of the predicate."""
        return self.mgr.dag_size(self.pred)

    def same_signature(self, other: Interface) -> bool:
        return (self.mgr is other.mgr and self.inputs == other.inputs
                and self.outputs == other.outputs)

    # ---------------------------------------------------------------- operators
    def __rshift__(self, other: Interface) -> Interface:
        """Series composition: self's outputs feed other's inputs."""
        return ops.series(self, other)

    def __mul__(self, other: Interface) -> Interface:
        """Parallel composition: no variable connects the two."""
        return ops.parallel(self, other)

    def __or__(self, other: Interface) -> Interface:
        """Shared refinement."""
        return ops.refine(self, other)

    def __le__(self, other: Interface) -> bool:
        """`self <= other`: self is an abstraction of other."""
        return ops.refines(self, other)

    def __ge__(self, other: Interface) -> bool:
        return other.__le__(self)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Interface):
            return NotImplemented
        return self.same_signature(other) and self.pred == other.pred

    def __hash__(self) -> int:
        return hash((tuple(sorted(self.inputs)), tuple(sorted(self.outputs)), self.pred))

    def __repr__(self) -> str:
        ins = ", ".join(f"{n}:{self.prec[n]}" for n in self.inputs)
        outs = ", ".join(f"{n}:{self.prec[n]}" for n in self.outputs)
        return f"Interface(inputs=[{ins}], outputs=[{outs}], nodes={self.nodes})"


def _full_bits(spaces: Mapping[str, Space], bits: Mapping[str, int] | None) -> dict[str, int]:
    bits = dict(bits or {})
    return {n: bits[n] for n in spaces if n in bits}
