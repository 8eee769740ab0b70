"""DecompCPre gives exactly the BDD of the monolithic predecessor of the composition, for
parallel components, series chains, components with two outputs, and every valid order."""

from __future__ import annotations

import itertools
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redax import (
    CompositionError,
    ControlPre,
    DecompCPre,
    SynthesisError,
    UnknownVariableError,
    compose,
)
from tests.synthesis.randsys import STATES, STRUCTURES, manager, random_sink, relation


def _build(structure: str, seed: int, p_block: float):
    mgr = manager()
    rng = random.Random(seed)
    comps = [relation(mgr, i, o, rng, p_block) for i, o in STRUCTURES[structure]]
    return mgr, rng, comps


def _valid_orders(comps):
    for perm in itertools.permutations(range(len(comps))):
        ok = all(not (set(comps[a].outputs) & set(comps[b].inputs))
                 for k, a in enumerate(perm) for b in perm[k + 1:])
        yield perm, ok


@settings(max_examples=60)
@given(st.sampled_from(sorted(STRUCTURES)), st.integers(0, 2**31), st.floats(0.0, 0.5),
       st.booleans(), st.floats(0.5, 0.95))
def test_decomposed_equals_monolithic(structure: str, seed: int, p_block: float,
                                      fine: bool, density: float) -> None:
    mgr, rng, comps = _build(structure, seed, p_block)
    mono = ControlPre(compose(*comps), STATES, ["u"])
    for _ in range(3):
        z = random_sink(mgr, rng, fine, density)
        zn = z.pred
        expected_pairs = mono.pairs_node(zn)
        expected_pre = mono.pre_node(zn)
        for perm, ok in _valid_orders(comps):
            if not ok:
                continue
            dec = DecompCPre(comps, STATES, ["u"], elim_order=list(perm))
            assert dec.pairs_node(zn) == expected_pairs
            assert dec.pre_node(zn) == expected_pre
    dec = DecompCPre(comps, STATES, ["u"])
    assert dec.nonblocking_node() == mono.nonblocking_node()
    assert dec(z) == mono(z)
    assert dec.pairs(z) == mono.pairs(z)


@pytest.mark.parametrize("structure", sorted(STRUCTURES))
def test_fixed_seeds_are_nontrivial_and_equal(structure: str) -> None:
    nontrivial = 0
    for seed in range(12):
        mgr, rng, comps = _build(structure, seed, 0.2)
        z = random_sink(mgr, rng, fine=bool(seed % 2), p=0.85)
        expected = ControlPre(compose(*comps), STATES, ["u"]).pre_node(z.pred)
        assert DecompCPre(comps, STATES, ["u"]).pre_node(z.pred) == expected
        nontrivial += expected not in (mgr.true, mgr.false)
    assert nontrivial >= 8


@pytest.mark.parametrize("structure", ["series_chain", "two_outputs", "deep_chain"])
def test_invalid_elimination_order_is_refused(structure: str) -> None:
    _, _, comps = _build(structure, 1, 0.2)
    bad = [perm for perm, ok in _valid_orders(comps) if not ok]
    assert bad
    for perm in bad:
        with pytest.raises(SynthesisError, match="elimination order"):
            DecompCPre(comps, STATES, ["u"], elim_order=list(perm))
    with pytest.raises(SynthesisError, match="exactly once"):
        DecompCPre(comps, STATES, ["u"], elim_order=[0, 0, 1][: len(comps)])


def test_decomposed_refuses_shared_outputs_and_feedback() -> None:
    mgr = manager()
    rng = random.Random(3)
    a = relation(mgr, ["x1", "u"], ["x1n"], rng)
    b = relation(mgr, ["x2", "u"], ["x1n"], rng)
    with pytest.raises(CompositionError):
        DecompCPre([a, b], STATES, ["u"])
    c = relation(mgr, ["x1", "w2"], ["w"], rng)
    d = relation(mgr, ["w", "x2"], ["w2"], rng)
    with pytest.raises(CompositionError):
        DecompCPre([c, d], STATES, ["u"])


def test_decomposed_needs_every_next_state_produced() -> None:
    mgr = manager()
    rng = random.Random(4)
    a = relation(mgr, ["x1", "x2", "u"], ["x1n"], rng)
    with pytest.raises(UnknownVariableError, match="x2n"):
        DecompCPre([a], STATES, ["u"])


def test_default_order_replaces_shared_states_first() -> None:
    _, _, comps = _build("parallel", 0, 0.2)
    # comps[0] produces x1n and comps[1] reads x1: comps[0] goes first
    assert DecompCPre(comps, STATES, ["u"]).order == comps
    assert DecompCPre(comps[::-1], STATES, ["u"]).order == comps
    _, _, chain = _build("deep_chain", 0, 0.2)
    assert DecompCPre(chain, STATES, ["u"]).order == chain[::-1]  # downstream first
