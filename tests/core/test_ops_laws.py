"""Laws of the interface operators on random small interfaces (paper, sections 3-5).

`A <= B` reads "A abstracts B". Abstractions are drawn as `~Blocked & nb B & (B | Extra)`, so each
test first checks that the drawn pair really is ordered before checking the law.
"""

from __future__ import annotations

from hypothesis import event, given, settings
from hypothesis import strategies as st

from redax import Interface, Manager
from redax.core.ops import (
    coarsen,
    compose,
    ihide,
    ohide,
    parallel,
    refine,
    refine_all,
    refines,
    series,
    shared_refinable,
)
from tests.strategies import Signature, abstractions, interfaces, signatures, small_spaces

EXAMPLES = settings(max_examples=100, deadline=None)


def _nb(f: Interface):
    return f.mgr.exist(f.mgr.bits_of(f.outputs), f.pred)


# ------------------------------------------------------------------------ the partial order
@EXAMPLES
@given(st.data(), signatures())
def test_order_is_reflexive_and_false_is_bottom(data, sig: Signature) -> None:
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    bottom = Interface(mgr, sig.inputs, sig.outputs, mgr.false, bits=sig.bits)
    assert a <= a
    assert bottom <= a
    assert refines(bottom, bottom)
    # only false lies below false
    assert (a <= bottom) == (a.pred == mgr.false)


@EXAMPLES
@given(st.data(), signatures())
def test_drawn_abstractions_are_abstractions_and_order_is_transitive(data, sig: Signature
                                                                     ) -> None:
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    a1 = data.draw(abstractions(a)).apply(a)
    a2 = data.draw(abstractions(a1)).apply(a1)
    assert a1 <= a and a2 <= a1
    assert a2 <= a
    # the definition, spelled out: nb A1 => nb A and (nb A1 & A) => A1
    nb1, nb = _nb(a1), _nb(a)
    assert nb1 & ~nb == mgr.false
    assert nb1 & a.pred & ~a1.pred == mgr.false


@EXAMPLES
@given(st.data(), signatures())
def test_order_matches_its_definition_on_random_pairs(data, sig: Signature) -> None:
    mgr = Manager()
    a, b = data.draw(interfaces(sig)).build(mgr), data.draw(interfaces(sig)).build(mgr)
    for p, q in ((a, b), (b, a)):
        nbp, nbq = _nb(p), _nb(q)
        expected = (nbp & ~nbq) == mgr.false and (nbp & q.pred & ~p.pred) == mgr.false
        assert (p <= q) == expected


@EXAMPLES
@given(st.data(), signatures())
def test_order_is_antisymmetric(data, sig: Signature) -> None:
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    if data.draw(st.booleans(), label="draw an abstraction"):
        b = data.draw(abstractions(a)).apply(a)
    else:
        b = data.draw(interfaces(sig)).build(mgr)
    if a <= b and b <= a:
        event("mutual abstractions")
        assert a == b
    same = Interface(mgr, sig.inputs, sig.outputs, a.pred, bits=sig.bits)
    assert a <= same and same <= a


# ------------------------------------------------------------------------ monotonicity
@EXAMPLES
@given(st.data(), signatures(n_inputs=(1, 2), n_outputs=2))
def test_ohide_is_monotone(data, sig: Signature) -> None:
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    a1 = data.draw(abstractions(a)).apply(a)
    assert a1 <= a
    names = data.draw(st.sampled_from([["y"], ["z"], ["y", "z"]]))
    h, h1 = ohide(names, a), ohide(names, a1)
    assert h1 <= h
    assert h.pred == mgr.exist(mgr.bits_of(names), a.pred)
    assert set(h.outputs) == set(sig.outputs) - set(names)


@EXAMPLES
@given(st.data(), signatures(n_inputs=(2, 3), n_outputs=0))
def test_ihide_is_monotone(data, sig: Signature) -> None:
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    a1 = data.draw(abstractions(a)).apply(a)
    assert a1 <= a
    assert a1.pred & ~a.pred == mgr.false  # for sinks, abstraction is inclusion
    names = data.draw(st.sampled_from([["x"], ["u"], ["x", "u"]]))
    h, h1 = ihide(names, a), ihide(names, a1)
    assert h1 <= h
    assert h.pred == mgr.exist(mgr.bits_of(names), a.pred)
    assert h.is_sink and set(h.inputs) == set(sig.inputs) - set(names)


def _pipeline(data, mgr: Manager) -> tuple[Interface, Interface]:
    """F(x, u -> y) feeding G(y, w -> z), on random small spaces."""
    sp = {n: data.draw(small_spaces(max_bits=2), label=n) for n in ("x", "u", "y", "w", "z")}
    spaces = {n: s for n, (s, _) in sp.items()}
    bits = {n: b for n, (_, b) in sp.items()}
    f_sig = Signature({"x": spaces["x"], "u": spaces["u"]}, {"y": spaces["y"]},
                      {n: bits[n] for n in ("x", "u", "y")})
    g_sig = Signature({"y": spaces["y"], "w": spaces["w"]}, {"z": spaces["z"]},
                      {n: bits[n] for n in ("y", "w", "z")})
    return data.draw(interfaces(f_sig)).build(mgr), data.draw(interfaces(g_sig)).build(mgr)


@EXAMPLES
@given(st.data())
def test_series_composition_is_monotone_and_matches_definition(data) -> None:
    mgr = Manager()
    f, g = _pipeline(data, mgr)
    f1, g1 = data.draw(abstractions(f)).apply(f), data.draw(abstractions(g)).apply(g)
    assert f1 <= f and g1 <= g
    c, c1 = compose(f, g), compose(f1, g1)
    assert c1 <= c
    assert (f1 >> g1) <= (f >> g)
    # comp(F, G) = F & G & Ay (F => nb G), signature ({x, u, w}, {y, z})
    nb_g = mgr.exist(mgr.bits_of(["z"]), g.pred)
    assert c.pred == f.pred & g.pred & mgr.forall(mgr.bits_of(["y"]), ~f.pred | nb_g)
    assert set(c.inputs) == {"x", "u", "w"} and set(c.outputs) == {"y", "z"}
    # the order of the operands does not matter to compose (it finds the direction)
    assert compose(g, f) == c
    assert series(f, g) == c


@EXAMPLES
@given(st.data(), signatures(n_inputs=1, n_outputs=1, in_names=("x",), out_names=("y",)),
       signatures(n_inputs=1, n_outputs=1, in_names=("u",), out_names=("z",)))
def test_parallel_composition_is_monotone_and_reduces_to_and(data, s1: Signature, s2: Signature
                                                             ) -> None:
    mgr = Manager()
    f, g = data.draw(interfaces(s1)).build(mgr), data.draw(interfaces(s2)).build(mgr)
    f1, g1 = data.draw(abstractions(f)).apply(f), data.draw(abstractions(g)).apply(g)
    assert f1 <= f and g1 <= g
    c = compose(f, g)
    assert c.pred == f.pred & g.pred
    assert (f * g) == c and parallel(g, f).pred == c.pred
    assert compose(f1, g1) <= c
    assert (f1 * g1) <= (f * g)


@EXAMPLES
@given(st.data())
def test_nary_compose_equals_folded_binary_compose(data) -> None:
    mgr = Manager()
    f, g = _pipeline(data, mgr)
    zs = Signature({"z": g.outputs["z"]}, {}, {"z": g.prec["z"]})
    sink = data.draw(interfaces(zs)).build(mgr)
    assert compose(sink, g, f) == compose(compose(f, g), sink)
    assert compose(f, g, sink) == (f >> g) >> sink
    # series composition is associative
    assert compose(f, compose(g, sink)) == compose(compose(f, g), sink)


@EXAMPLES
@given(st.data(), signatures(n_inputs=2, n_outputs=(1, 2), dynamic=True))
def test_coarsen_is_monotone_and_an_abstraction(data, sig: Signature) -> None:
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    a1 = data.draw(abstractions(a)).apply(a)
    assert a1 <= a
    target = {n: data.draw(st.integers(0, sig.bits[n]), label=f"bits {n}") for n in sig.vars}
    c, c1 = coarsen(a, target), coarsen(a1, target)
    assert c1 <= c
    assert c <= a  # coarsening moves down the order
    assert c.prec == {n: min(target[n], sig.bits[n]) for n in sig.vars}


@EXAMPLES
@given(st.data(), signatures(n_inputs=2, n_outputs=(0, 2), dynamic=True))
def test_coarsen_matches_formulas(data, sig: Signature) -> None:
    """`E lsb. F & A lsb. nb F` on inputs, `E lsb. F` on outputs; sinks (no outputs, which take
    the shortcut `A lsb. F`) included."""
    mgr = Manager()
    a = data.draw(interfaces(sig)).build(mgr)
    name = data.draw(st.sampled_from(sorted(sig.vars)))
    k = data.draw(st.integers(0, sig.bits[name] - 1))
    lsb = [f"{name}_{j}" for j in range(k, sig.bits[name])]
    c = coarsen(a, {name: k})
    if name in sig.inputs:
        nb = mgr.exist(mgr.bits_of(sig.outputs), a.pred)
        expected = mgr.exist(lsb, a.pred) & mgr.forall(lsb, nb)
    else:
        expected = mgr.exist(lsb, a.pred)
    assert c.pred == expected
    assert c.prec[name] == k
    assert not mgr.support(c.pred) & set(lsb)


# ------------------------------------------------------------------------ shared refinement
@EXAMPLES
@given(st.data(), signatures())
def test_refine_is_the_least_upper_bound(data, sig: Signature) -> None:
    mgr = Manager()
    c = data.draw(interfaces(sig)).build(mgr)  # a common refinement of a and b
    a, b = data.draw(abstractions(c)).apply(c), data.draw(abstractions(c)).apply(c)
    assert a <= c and b <= c
    assert shared_refinable(a, b)
    r = refine(a, b)
    assert a <= r and b <= r
    assert r <= c
    assert (a | b) == r
    nba, nbb = _nb(a), _nb(b)
    assert r.pred == (nba | nbb) & (~nba | a.pred) & (~nbb | b.pred)


@EXAMPLES
@given(st.data(), signatures())
def test_refine_of_random_pairs_is_an_upper_bound_when_refinable(data, sig: Signature) -> None:
    mgr = Manager()
    a, b = data.draw(interfaces(sig)).build(mgr), data.draw(interfaces(sig)).build(mgr)
    obits = mgr.bits_of(sig.outputs)
    expected = (_nb(a) & _nb(b) & ~mgr.exist(obits, a.pred & b.pred)) == mgr.false
    assert shared_refinable(a, b) == expected
    event("shared refinable" if expected else "not shared refinable")
    if expected:
        r = refine(a, b)
        assert a <= r and b <= r
    else:
        assert not (a <= refine(a, b, check=False) and b <= refine(a, b, check=False))


@EXAMPLES
@given(st.data(), signatures())
def test_refine_is_associative_and_commutative(data, sig: Signature) -> None:
    mgr = Manager()
    top = data.draw(interfaces(sig)).build(mgr)
    a, b, c = (data.draw(abstractions(top)).apply(top) for _ in range(3))
    assert refine(a, b) == refine(b, a)
    assert refine(refine(a, b), c) == refine(a, refine(b, c))
    assert refine_all([a, b, c]) == refine(refine(a, b), c)


@EXAMPLES
@given(st.data(), signatures(n_inputs=2, n_outputs=0))
def test_refine_of_sinks_is_disjunction(data, sig: Signature) -> None:
    mgr = Manager()
    a, b = data.draw(interfaces(sig)).build(mgr), data.draw(interfaces(sig)).build(mgr)
    assert refine(a, b).pred == a.pred | b.pred
    assert a <= refine(a, b) and b <= refine(a, b)


@EXAMPLES
@given(st.data(), signatures(n_inputs=0, n_outputs=2))
def test_refine_of_sources_is_conjunction(data, sig: Signature) -> None:
    mgr = Manager()
    a, b = data.draw(interfaces(sig)).build(mgr), data.draw(interfaces(sig)).build(mgr)
    if (a.pred & b.pred) != mgr.false:
        assert refine(a, b).pred == a.pred & b.pred
    elif a.pred != mgr.false and b.pred != mgr.false:
        assert not shared_refinable(a, b)


# ------------------------------------------------------------------------ controlled predecessor
@EXAMPLES
@given(st.data())
def test_composite_cpre_equals_direct_formula(data) -> None:
    """Proposition 1: ihide(u, ohide(x+, comp(F, Z))) = Eu (Ex+ F & Ax+ (F => Z))."""
    mgr = Manager()
    xs, xb = data.draw(small_spaces(max_bits=3), label="x")
    us, ub = data.draw(small_spaces(max_bits=2), label="u")
    mgr.register("x", xs)
    mgr.register("x_next", xs)
    mgr.declare("x", "x_next", bits=xb)
    f_sig = Signature({"x": xs, "u": us}, {"x_next": xs}, {"x": xb, "u": ub, "x_next": xb})
    z_sig = Signature({"x_next": xs}, {}, {"x_next": xb})
    f = data.draw(interfaces(f_sig)).build(mgr)
    z = data.draw(interfaces(z_sig)).build(mgr)
    cpre = ihide("u", ohide("x_next", compose(f, z)))
    xn, u = mgr.bits_of(["x_next"]), mgr.bits_of(["u"])
    direct = mgr.exist(u, mgr.exist(xn, f.pred) & mgr.forall(xn, ~f.pred | z.pred))
    assert cpre.pred == direct
    assert cpre.is_sink and set(cpre.inputs) == {"x"}
