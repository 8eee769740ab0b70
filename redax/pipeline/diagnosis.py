"""Why a winning set is empty: the game step where it shrank to nothing, and the component
whose abstraction blocks the most.

A component `F_i(x_reads, u) -> x_i'` blocks an input where the successor box of its sample
left the grid (or a held frame left the safe box). A state cell where every control blocks in
some component can never be winning; `stuck_i` counts those cells of its own inputs,
`{x : forall u. not exists x_i'. F_i(x, u, x_i')}`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from redax.core.interface import Interface
from redax.synthesis.games import GameResult


def stuck_cells(f: Interface, controls: Iterable[str]) -> tuple[int, int]:
    """`(stuck, cells)`: the cells of `f`'s state inputs where every control blocks, of all
    its state-input cells."""
    mgr = f.mgr
    states = [x for x in f.inputs if x not in set(controls)]
    us = [u for u in f.inputs if u not in states]
    nb = mgr.exist(mgr.bits_of(f.outputs), f.pred) & f.valid(us)
    some = mgr.exist(mgr.bits_of(us), nb)
    bits = len(f.bits_of(states))
    valid = f.valid(states)
    return mgr.count(valid & ~some, bits), mgr.count(valid, bits)


def why_empty(game: GameResult, interfaces: Mapping[str, Interface],
              controls: Iterable[str]) -> str | None:
    """Lines that say where an empty winning set came from (None when it is not empty): the
    first game step with no state left, and each component's blocked samples and stuck cells,
    the one with the most stuck cells first."""
    if game.winning.count() > 0:
        return None
    controls = list(controls)
    trace = game.trace
    first = next((r.step for r in trace if r.states == 0), None)
    sizes = ", ".join(f"{r.states:,}" for r in trace[:8]) + (", ..." if len(trace) > 8 else "")
    lines = [f"the winning set is empty: no state was left after game step {first}"
             f" (states per step: {sizes})" if first is not None else
             "the winning set is empty from the start: the objective's box holds no whole cell"]
    rows = []
    for name, f in interfaces.items():
        stuck, cells = stuck_cells(f, controls)
        meta = f.meta
        held = meta.get("held_frame_blocked")
        rows.append((stuck / max(cells, 1), f"  {name}: every control blocks on {stuck:,} of "
                     f"{cells:,} cells of its state inputs; "
                     f"{meta.get('blocked_samples', 0):,} of {meta.get('samples', 0):,} samples "
                     "blocked" + (f", {held:,} by a held frame leaving the safe box"
                                  if held else "")))
    rows.sort(key=lambda r: -r[0])
    if rows:
        lines.append("the component that blocks the most comes first; a sample blocks where "
                     "its successor box leaves the grid:")
        lines += [text for _, text in rows]
    return "\n".join(lines)
