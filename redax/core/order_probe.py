"""The variable order a game keeps: chosen by measuring its first steps in two layouts.

`declare_by_sharing` lays the groups out with those read by more components on top; that
keeps the intermediate sinks of the decomposed predecessor small where a shared variable (the
Dubins heading) couples the components. The other layout puts the states read by fewer
components on top and the controls at the bottom, so that a controller relation `C(x, u)`
shares its state structure across inputs. Which is faster depends on the sets the game builds,
not on the structure alone: the Dubins vehicle and SCOTS's vehicle read the same variables in
the same way, yet the first layout is 21x faster on the Dubins reach game and the second 6x
faster on SCOTS's maze.

So a game whose manager has the default layout (no `order` was given) measures, after its
first steps, the BDD nodes of its iterate and of its state-input pairs in both layouts, and
keeps the smaller. The other layout is counted on a scratch copy of those two BDDs
(`Manager.sizes_in_order`); only when it is kept do the groups move in place (`Manager.reorder`;
every BDD stays the same set). Moving every live node there and back cost the Dubins game
0.19 s of its 1.3 s, where the copy costs 15 ms. Where a memory cap leaves no room for the
copy, the layout stays.

Node counts, not seconds, decide: the choice is the same on every run and every machine. After
2 steps they already point the way the whole game's seconds do: 825 against 556 nodes of the
iterate and pairs on SCOTS's vehicle (the game 6x faster in the second layout; after 6 steps
2,610 against 1,785), 4,328 against 8,687 on the Dubins game (21x faster in the first). Results
never depend on the layout, only speed. The choice is recorded in `mgr.layout.chosen`, and made
once per manager.
"""

from __future__ import annotations

import time

from redax.core.bdd import GroupLayout, Manager, Node, is_memory_error

MIN_NODES = 500
"""Pair nodes from which the layouts are compared (smaller BDDs do not tell them apart); each
step before the comparison runs in the layout the game may leave."""
MAX_STEPS = 10
"""Steps after which they are compared whatever the pairs' size."""
MARGIN = 0.9
"""The other layout is kept when its nodes are at most this share of the current one's."""
MAX_LIVE_NODES = 2_000_000
"""Above this many live nodes the game keeps its order (moving them would cost too much)."""


def layouts(mgr: Manager) -> tuple[list[str], list[str]] | None:
    """The two candidate group orders (top first) of `mgr`: its current one, and the states
    by reads ascending (in the order the specs first name them among equals) above the
    controls; None when the order was given, already chosen, or both are the same."""
    lay = mgr.layout
    if lay is None or lay.explicit or lay.chosen is not None:
        return None
    current = mgr.group_order()
    states = [g for g in lay.groups if g not in lay.controls]
    controls = [g for g in lay.groups if g in lay.controls]
    other = sorted(states, key=lambda g: lay.reads.get(g, 0)) + controls
    return None if other == current else (current, other)


def levels_of(mgr: Manager, layout: GroupLayout, groups: list[str]) -> dict[str, int]:
    """Bit -> level for `groups` (of `layout`) top first, each group's bits in their present
    relative order; bits of no group go below them, in their present order."""
    every = [b for n in mgr.variables for b in mgr.bits(n)]
    placed: list[str] = []
    for g in groups:
        bits = [b for n in layout.groups[g] for b in mgr.bits(n)]
        placed += sorted(bits, key=mgr.level_of)
    seen = set(placed)
    placed += sorted((b for b in every if b not in seen), key=mgr.level_of)
    return {b: k for k, b in enumerate(placed)}


class OrderProbe:
    """After each game step (`measured`), until the comparison is made: compares the nodes of
    the iterate and the pairs in the two layouts, and keeps the smaller."""

    def __init__(self, mgr: Manager, layout: GroupLayout,
                 candidates: tuple[list[str], list[str]]) -> None:
        self.mgr = mgr
        self.layout = layout
        self.candidates = candidates
        self.steps = 0
        self.done = False

    def measured(self, z: Node, pairs: Node) -> None:
        """The game's iterate `z` and its state-input pairs after one more step."""
        self.steps += 1
        nodes = Manager.dag_size(pairs)
        if nodes < MIN_NODES and self.steps < MAX_STEPS:
            return
        t = time.process_time()
        other = levels_of(self.mgr, self.layout, self.candidates[1])
        current, moved = nodes + Manager.dag_size(z), None
        try:
            moved = sum(self.mgr.sizes_in_order({"pairs": pairs, "z": z}, other).values())
        except Exception as exc:  # no room under the memory cap: the layout stays
            if not is_memory_error(exc):
                raise
        keep = 1 if moved is not None and moved <= MARGIN * current else 0
        if keep == 1:
            self.mgr.reorder(other)
        self.done = True
        self.layout.chosen = {"order": list(self.candidates[keep]),
                              "candidates": [list(c) for c in self.candidates],
                              "after_steps": self.steps, "nodes": [current, moved],
                              "probe_cpu_seconds": round(time.process_time() - t, 6)}


def order_probe(mgr: Manager) -> OrderProbe | None:
    """A probe for a game on `mgr`, or None where the order stays (see `layouts`)."""
    candidates = layouts(mgr)
    if candidates is None or mgr.layout is None or mgr.node_count() > MAX_LIVE_NODES:
        return None
    return OrderProbe(mgr, mgr.layout, candidates)
