"""The operators on relational interfaces (paper, sections 3-5 and the appendix).

- `ohide(w, F) = Ew. F` over outputs w; `ihide(w, F) = Ew. F` over inputs of a sink.
- `nonblock(F) = Eo. F`.
- `compose(F1, F2) = F1 & F2 & Ao1. (F1 => nb F2)` when F1 feeds F2 (series); `F1 & F2` otherwise.
- `refine(F1, F2) = (nb F1 | nb F2) & (nb F1 => F1) & (nb F2 => F2)`, for shared refinable
  operands: `nb F1 & nb F2 => Eo. (F1 & F2)`.
- `coarsen(F, {x: k})`: input x -> `E lsb. F & A lsb. nb F`; output x -> `E lsb. F`.
- `refines(A, B)` (A <= B, A abstracts B): `nb A => nb B` and `nb A & B => A`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TypeVar

from redax.core.bdd import bit_name
from redax.core.relation import Relation
from redax.errors import (
    CompositionError,
    NotASinkError,
    NotRefinableError,
    PrecisionError,
    SignatureMismatchError,
    UnknownVariableError,
)

F = TypeVar("F", bound=Relation)
"""An interface class: each operator returns its operand's own class."""


def _as_names(names: str | Iterable[str]) -> list[str]:
    return [names] if isinstance(names, str) else list(names)


def _same_manager(*fs: F) -> None:
    for f in fs[1:]:
        if f.mgr is not fs[0].mgr:
            raise SignatureMismatchError(f"interfaces {fs[0]} and {f} live in different managers")


def _merge_prec(*fs: F) -> dict[str, int]:
    prec: dict[str, int] = {}
    for f in fs:
        for v, n in f.prec.items():
            prec[v] = max(prec.get(v, 0), n)
    return prec


def _check_members(f: F, names: list[str], where: dict, role: str) -> None:
    missing = [n for n in names if n not in where]
    if missing:
        raise UnknownVariableError(
            f"{missing} are not {role} of {f} ({role}: {sorted(where)})"
        )


# ---------------------------------------------------------------------------------- hiding
def ohide(names: str | Iterable[str], f: F) -> F:
    """Hide outputs: `Ew. F`, signature `(i, o \\ w)`."""
    names = _as_names(names)
    _check_members(f, names, f.outputs, "outputs")
    pred = f.mgr.exist(f.mgr.bits_of(names), f.pred)
    outs = {k: s for k, s in f.outputs.items() if k not in names}
    return type(f).from_checked(f.mgr, f.inputs, outs, pred, f.prec, f.meta)


def ihide(names: str | Iterable[str], f: F) -> F:
    """Hide inputs of a sink: `Ew. F`, signature `(i \\ w, {})`."""
    if not f.is_sink:
        raise NotASinkError(f"ihide is defined for sinks only; {f} has outputs {sorted(f.outputs)}")
    names = _as_names(names)
    _check_members(f, names, f.inputs, "inputs")
    pred = f.mgr.exist(f.mgr.bits_of(names), f.pred)
    ins = {k: s for k, s in f.inputs.items() if k not in names}
    return type(f).from_checked(f.mgr, ins, {}, pred, f.prec, f.meta)


def nonblock(f: F) -> F:
    """The sink of non-blocking inputs `nb(F) = Eo. F`."""
    pred = f.mgr.exist(f.mgr.bits_of(f.outputs), f.pred)
    return type(f).from_checked(f.mgr, f.inputs, {}, pred, f.prec)


# ---------------------------------------------------------------------------------- composition
def _direction(f1: F, f2: F) -> tuple[F, F, set[str]]:
    """Order a pair as (upstream, downstream, connecting variables); refuse loops and clashes."""
    _same_manager(f1, f2)
    shared = set(f1.outputs) & set(f2.outputs)
    if shared:
        raise CompositionError(f"{f1} and {f2} share outputs {sorted(shared)}")
    io12 = set(f1.outputs) & set(f2.inputs)
    io21 = set(f2.outputs) & set(f1.inputs)
    if io12 and io21:
        raise CompositionError(
            f"feedback loop: {sorted(io12)} flow from {f1} to {f2} and {sorted(io21)} flow back"
        )
    return (f2, f1, io21) if io21 else (f1, f2, io12)


def compose(*fs: F) -> F:
    """Compose an acyclic set of interfaces (binary series/parallel composition, folded)."""
    if not fs:
        raise CompositionError("compose needs at least one interface")
    order = topological(fs) if len(fs) > 2 else list(fs)
    out = order[0]
    for f in order[1:]:
        out = _compose2(out, f)
    return out


def _compose2(f1: F, f2: F) -> F:
    up, down, io = _direction(f1, f2)
    mgr = up.mgr
    pred = up.pred & down.pred
    if io:
        # A o1. (F1 => nb F2)  ==  ~ E o1. (F1 & ~nb F2)
        nb_down = mgr.exist(mgr.bits_of(down.outputs), down.pred)
        pred &= ~mgr.and_exists(up.pred, ~nb_down, mgr.bits_of(up.outputs))
    inputs = {k: s for k, s in {**up.inputs, **down.inputs}.items() if k not in io}
    outputs = {**up.outputs, **down.outputs}
    return type(up).from_checked(mgr, inputs, outputs, pred, _merge_prec(up, down))


def topological(fs: Sequence[F]) -> list[F]:
    """Order interfaces so that each one's inputs come from earlier ones; refuse cycles."""
    n = len(fs)
    for a in range(n):
        for b in range(a + 1, n):
            shared = set(fs[a].outputs) & set(fs[b].outputs)
            if shared:
                raise CompositionError(f"{fs[a]} and {fs[b]} share outputs {sorted(shared)}")
    feeds = {a: [b for b in range(n) if b != a and set(fs[a].outputs) & set(fs[b].inputs)]
             for a in range(n)}
    indeg = {b: sum(b in feeds[a] for a in range(n)) for b in range(n)}
    ready = [a for a in range(n) if indeg[a] == 0]
    order: list[int] = []
    while ready:
        a = ready.pop(0)
        order.append(a)
        for b in feeds[a]:
            indeg[b] -= 1
            if indeg[b] == 0:
                ready.append(b)
    if len(order) < n:
        cyc = [fs[a] for a in range(n) if a not in order]
        names = sorted({v for f in cyc for v in f.outputs if any(v in g.inputs for g in cyc)})
        raise CompositionError(f"feedback loop among {cyc} through variables {names}")
    return [fs[a] for a in order]


def series(f1: F, f2: F) -> F:
    """`f1 >> f2`: f1's outputs feed f2's inputs (none of f2's may feed back)."""
    back = set(f2.outputs) & set(f1.inputs)
    if back:
        raise CompositionError(f"{f2} feeds {sorted(back)} back into {f1}; use f2 >> f1")
    return _compose2(f1, f2)


def parallel(f1: F, f2: F) -> F:
    """`f1 * f2`: composition of unconnected interfaces, `F1 & F2`."""
    links = (set(f1.outputs) & set(f2.inputs)) | (set(f2.outputs) & set(f1.inputs))
    if links:
        raise CompositionError(f"{f1} and {f2} are connected through {sorted(links)}; use >>")
    return _compose2(f1, f2)


# ---------------------------------------------------------------------------------- renaming
def rename(f: F, mapping: Mapping[str, str]) -> F:
    """Rename variables (old -> new); a new name takes the old one's space and precision."""
    mgr = f.mgr
    mapping = {k: v for k, v in mapping.items() if k != v}
    _check_members(f, list(mapping), f.vars, "variables")
    kept = set(f.vars) - set(mapping)
    clash = sorted(set(mapping.values()) & kept)
    if clash or len(set(mapping.values())) < len(mapping):
        raise SignatureMismatchError(f"renaming {mapping} would merge variables {clash} of {f}")
    bitmap: dict[str, str] = {}
    for old, new in mapping.items():
        mgr.register(new, f.vars[old])
        mgr.ensure_bits(new, f.prec[old])
        bitmap.update({bit_name(old, k): bit_name(new, k) for k in range(f.prec[old])})
    pred = mgr.let(bitmap, f.pred)
    ins = {mapping.get(k, k): s for k, s in f.inputs.items()}
    outs = {mapping.get(k, k): s for k, s in f.outputs.items()}
    prec = {mapping.get(k, k): n for k, n in f.prec.items()}
    return type(f).from_checked(mgr, ins, outs, pred, prec, f.meta)


# ---------------------------------------------------------------------------------- refinement
def _check_same_signature(f1: F, f2: F, op: str) -> None:
    _same_manager(f1, f2)
    if f1.inputs != f2.inputs or f1.outputs != f2.outputs:
        raise SignatureMismatchError(
            f"{op} needs identical signatures: inputs {sorted(f1.inputs)} vs {sorted(f2.inputs)}, "
            f"outputs {sorted(f1.outputs)} vs {sorted(f2.outputs)}"
        )


def shared_refinable(f1: F, f2: F) -> bool:
    """`nb F1 & nb F2 => Eo. (F1 & F2)`."""
    _check_same_signature(f1, f2, "shared_refinable")
    return _refinability_gap(f1, f2) == f1.mgr.false


def _refinability_gap(f1: F, f2: F):
    mgr = f1.mgr
    obits = mgr.bits_of(f1.outputs)
    nb1, nb2 = mgr.exist(obits, f1.pred), mgr.exist(obits, f2.pred)
    return nb1 & nb2 & ~mgr.and_exists(f1.pred, f2.pred, obits)


def refine(f1: F, f2: F, check: bool = True) -> F:
    """Shared refinement: the least upper bound of two shared refinable interfaces.

    With `check`, a violation of shared refinability raises `NotRefinableError` with an input
    where the two disagree (it is how an unsound over-approximation is caught).
    """
    _check_same_signature(f1, f2, "refine")
    mgr = f1.mgr
    obits = mgr.bits_of(f1.outputs)
    if not obits:  # sinks: refinement is disjunction
        return type(f1).from_checked(mgr, f1.inputs, {}, f1.pred | f2.pred, _merge_prec(f1, f2),
                                     f1.meta)
    if check:
        gap = _refinability_gap(f1, f2)
        if gap != mgr.false:
            raise NotRefinableError(
                f"{f1} and {f2} are not shared refinable: both accept input "
                f"{_describe(f1, gap)} but their outputs do not intersect there"
            )
    nb1, nb2 = mgr.exist(obits, f1.pred), mgr.exist(obits, f2.pred)
    pred = (nb1 | nb2) & (~nb1 | f1.pred) & (~nb2 | f2.pred)
    return type(f1).from_checked(mgr, f1.inputs, f1.outputs, pred, _merge_prec(f1, f2), f1.meta)


def refine_all(fs: Sequence[F], check: bool = True) -> F:
    """Shared refinement of many interfaces as a balanced tree (refine is associative)."""
    if not fs:
        raise SignatureMismatchError("refine_all needs at least one interface")
    level = list(fs)
    while len(level) > 1:
        nxt = [refine(level[k], level[k + 1], check) for k in range(0, len(level) - 1, 2)]
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    return level[0]


def _describe(f: F, region) -> str:
    """A human-readable box of one input cell inside `region`."""
    mgr = f.mgr
    bits = f.input_bits
    pick = mgr.pick(mgr.exist(set(mgr.support(region)) - set(bits), region), bits)
    if pick is None:
        return "<none>"
    parts = []
    for n, space in f.inputs.items():
        bv = tuple(pick.get(b, False) for b in f.bits_of([n]))
        try:
            lo, hi = space.box_of_bits(bv)
            parts.append(f"{n} in [{lo:.6g}, {hi:.6g}]")
        except Exception:  # noqa: BLE001 - a description must never fail
            parts.append(f"{n} bits {bv}")
    return "{" + ", ".join(parts) + "}"


def refines(a: F, b: F) -> bool:
    """`a <= b`: a abstracts b, i.e. `nb a => nb b` and `(nb a & b) => a`."""
    _check_same_signature(a, b, "refines")
    mgr = a.mgr
    obits = mgr.bits_of(a.outputs)
    nba, nbb = mgr.exist(obits, a.pred), mgr.exist(obits, b.pred)
    return (nba & ~nbb) == mgr.false and (nba & b.pred & ~a.pred) == mgr.false


# ---------------------------------------------------------------------------------- coarsening
def coarsen(f: F, bits: Mapping[str, int]) -> F:
    """Truncate dynamic-cover variables to `bits` (a coarser grid, an abstraction of f).

    Inputs: `E lsb. F & A lsb. nb F` (an input cell blocks if any finer cell in it blocks);
    outputs: `E lsb. F` (more output non-determinism).
    """
    mgr = f.mgr
    _check_members(f, list(bits), f.vars, "variables")
    in_lsb: list[str] = []
    all_lsb: list[str] = []
    prec = dict(f.prec)
    for name, k in bits.items():
        space = f.vars[name]
        if not space.dynamic:
            raise PrecisionError(f"{name!r} lives on {space!r}, which has a fixed precision")
        if k < 0:
            raise PrecisionError(f"cannot coarsen {name!r} to {k} bits")
        if k >= prec[name]:
            continue
        lsb = [bit_name(name, j) for j in range(k, mgr.declared_bits(name))]
        all_lsb += lsb
        if name in f.inputs:
            in_lsb += lsb
        prec[name] = k
    if not all_lsb:
        return f
    if not f.outputs:  # a sink: nb F = F, and E lsb. F & A lsb. F = A lsb. F
        pred = mgr.forall(in_lsb, f.pred)
    else:
        pred = mgr.exist(all_lsb, f.pred)
        if in_lsb:
            nb = mgr.exist(mgr.bits_of(f.outputs), f.pred)
            pred &= mgr.forall(in_lsb, nb)
    return type(f).from_checked(mgr, f.inputs, f.outputs, pred, prec, f.meta)
