"""Shared refinement built by the workers: for when the BDD building in the parent is the
bottleneck.

The samples are split into `parts` slices; worker j builds `F_j = refine_all(S_i, i in slice j)`
in a manager of its own (declared in the parent's variable order), and ships it as CUDD's JSON
dump (text, kept verbatim: dd reads it line by line). The parent loads each `F_j` and merges
them by a balanced tree of shared refinement. Shared refinement is associative and commutative,
so for shared-refinable samples `refine_all(F_j) = refine_all(S_i)`: the same BDD as `build`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from redax.abstraction.build import Samples, build, declare_by_sharing
from redax.abstraction.merge import merge_table, merge_tree, table_fits
from redax.abstraction.parallel import ExecutorChoice, run_tasks
from redax.abstraction.samplers import Axis
from redax.core.bdd import Manager, split_bit
from redax.core.interface import Interface
from redax.core.ops import refine_all
from redax.errors import NotRefinableError


def _part_task(shared: Any, ins: Sequence[Axis], outs: Sequence[Axis], order: list[str],
               in_lo: np.ndarray, in_hi: np.ndarray, out_lo: np.ndarray, out_hi: np.ndarray
               ) -> tuple[str, bool]:
    """Build one part in a fresh manager; its JSON dump (or "true" / "false") and whether its
    samples conflict."""
    mgr = Manager()
    for a in (*ins, *outs):
        mgr.register(a.name, a.space)
    for b in order:
        var, k = split_bit(b)
        mgr.ensure_bits(var, k + 1)
    merge = merge_table if table_fits(ins, outs, out_lo, out_hi) else merge_tree
    pred, conflict = merge(mgr, ins, outs, in_lo, in_hi, out_lo, out_hi)
    if pred == mgr.true or pred == mgr.false:
        return ("true" if pred == mgr.true else "false"), conflict
    return mgr.dumps({"pred": pred}), conflict


def _load(mgr: Manager, text: str) -> Any:
    if text in ("true", "false"):
        return mgr.true if text == "true" else mgr.false
    return mgr.loads(text)["pred"]


def build_in_workers(mgr: Manager, samples: Samples, executor: ExecutorChoice = "process",
                     parts: int = 8) -> Interface:
    """`build(mgr, samples)` with the per-part BDDs built on `executor` (see the module
    docstring); raises NotRefinableError where samples are not shared refinable."""
    spec = samples.spec
    declare_by_sharing(mgr, [spec])
    ins, outs = spec.axes("inputs"), spec.axes("outputs")
    keep = np.flatnonzero(samples.ok)
    if len(keep) == 0 or parts <= 1:
        return build(mgr, samples)
    order = sorted(mgr.bits_of([a.name for a in (*ins, *outs)]), key=mgr.level_of)
    cols = (samples.in_lo, samples.in_hi, samples.out_lo, samples.out_hi)
    tasks = [(ins, outs, order, *(c[idx] for c in cols))
             for idx in np.array_split(keep, min(parts, len(keep)))]
    results = run_tasks(_part_task, tasks, None, executor, desc="building")
    if any(conflict for _, conflict in results):
        raise NotRefinableError(f"samples of {sorted(spec.outputs)} are not shared refinable "
                                f"(the over-approximation {samples.meta.get('overapprox')} is "
                                f"not sound there)")
    bits = {a.name: a.bits for a in (*ins, *outs)}
    insp, outsp = {a.name: a.space for a in ins}, {a.name: a.space for a in outs}
    pieces = [Interface(mgr, insp, outsp, _load(mgr, text), bits) for text, _ in results]
    merged = refine_all(pieces, check=True)
    return Interface(mgr, insp, outsp, merged.pred, bits,
                     meta={**samples.meta, "merge": f"workers x{len(pieces)}"})
