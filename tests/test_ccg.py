import functools
import heapq
import itertools
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lsp_torch.semantics.ccg import NP, PHRASES, RULES, N, Slash, parse_category, semantic_type
from lsp_torch.semantics.chart import ChartParser
from lsp_torch.semantics.lexicon import Lexicon, induce_lexicon
from lsp_torch.semantics.logic import normalize, simplify
from lsp_torch.semantics.notation import from_string
from lsp_torch.semantics.tokens import Token, tokenize


def test_category_print_and_parse():
    c = parse_category("(N\\N)/N")
    assert c == Slash(Slash(N, False, N), True, N)
    assert str(c) == "(N\\N)/N"
    assert str(semantic_type(c)) == "<<e,t>,<<e,t>,<e,t>>>"
    with pytest.raises(ValueError):
        parse_category("(N/N")


def test_application_and_composition():
    adj = (parse_category("N/N"), from_string("λf.λx.red(x) ∧ f(x)"))
    adj2 = (parse_category("N/N"), from_string("λf.λx.small(x) ∧ f(x)"))
    noun = (N, from_string("λx.ball(x)"))
    cat, term = RULES["forward_application"](*adj, *noun)
    assert cat == N and term == from_string("λx.red(x) ∧ ball(x)")
    cat, comp = RULES["forward_composition"](*adj2, *adj)
    assert cat == parse_category("N/N")
    assert simplify(comp(noun[1])) == from_string("λx.small(x) ∧ red(x) ∧ ball(x)")
    assert RULES["backward_application"](*adj, *noun) is None


def _fig2_lexicon() -> Lexicon:
    lex = Lexicon(mode="lsp")
    lex.add("orange", "orange", "N/N", "λf.λx.orange(x) ∧ f(x)", "ADJ")
    lex.add("mug", "mug", "N", "λx.mug(x)", "NOUN")
    lex.add("on", "on", "(N\\N)/NP", "λf.λg.λx.∃y.g(x) ∧ on-rel(x,y) ∧ f(y)", "ADP")
    lex.add("the", "the", "NP/N", "λf.f", "det")
    lex.add("table", "table", "N", "λx.table(x)", "NOUN")
    return lex


def test_derivation_of_figure_2b():
    toks = [Token(w, w, "X") for w in "orange mug on the table".split()]
    parses = ChartParser(_fig2_lexicon()).parse(toks, {"skip": -1.0}, k=5)
    best = parses[0]
    assert best.skipped == ()
    assert str(best.term) == "λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ table(y)"
    assert best.feature_counts()["rule:forward_application"] >= 2


def test_induced_lexicon_parses_figure_2b_from_text():
    lex = induce_lexicon(["orange mug on the table"])
    parses = ChartParser(lex).parse(tokenize("orange mug on the table"), {"skip": -1.0}, k=10)
    assert from_string("λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ table(y)") in {p.term for p in parses}


def test_skipping_is_a_scored_feature():
    lex = _fig2_lexicon()
    toks = [Token(w, w, "X") for w in "orange xyzzy mug".split()]
    parses = ChartParser(lex).parse(toks, {"skip": -1.0, "skip:X": -0.5}, k=3)
    assert parses and parses[0].term == from_string("λx.orange(x) ∧ mug(x)")
    assert parses[0].skipped == (1,)
    assert parses[0].score == pytest.approx(-1.5)
    assert parses[0].feature_counts()["skip"] == 1


def _brute_force(lex: Lexicon, toks: list[Token]) -> set:
    """Every meaning of category N or NP over all bracketings and entry choices (no skipping)."""
    rules = [RULES["forward_application"], RULES["backward_application"]]

    def spans(i: int, j: int) -> set:
        if j == i + 1:
            out = {(e.category, e.term) for e in lex.lookup(toks[i])}
        else:
            out = set()
            for m in range(i + 1, j):
                for (lc, ls), (rc, rs) in itertools.product(spans(i, m), spans(m, j)):
                    for r in rules:
                        got = r(lc, ls, rc, rs)
                        if got is not None:
                            out.add(got)
        return out | {(NP, t) for c, t in out if c == N}  # the unary rule N => NP

    return {normalize(t) for c, t in spans(0, len(toks)) if c in PHRASES}


class _Exhaustive(ChartParser):
    """The chart with every candidate of a cell put on the heap at once (each its own one-cell grid, same keys):
    what lazy expansion must reproduce."""

    def _cubes(self, *args):  # type: ignore[no-untyped-def]
        heap, cubes = super()._cubes(*args)
        flat_heap, flat = [], []
        for cat, rule, lefts, rights, lpos, rpos, bonus, prefix, skip_at in cubes:
            for a in range(len(lefts)):
                for b in range(1 if rights is None else len(rights)):
                    r = None if rights is None else [rights[b]]
                    score = lefts[a].score + (0.0 if r is None else r[0].score) + bonus
                    flat_heap.append((-score, prefix, lpos[a], 0 if r is None else rpos[b], len(flat), 0, 0))
                    flat.append((cat, rule, [lefts[a]], r, [lpos[a]], None if r is None else [rpos[b]], bonus,
                                 prefix, skip_at))  # fmt: skip
        heapq.heapify(flat_heap)
        return flat_heap, flat


@pytest.mark.parametrize("beam", [1, 2, 4, 12])
@pytest.mark.parametrize("seed", [0, 1])
def test_lazy_cells_equal_exhaustive_ranking(beam, seed):
    """Cube pruning fills each cell exactly as ranking every candidate would, ties included (weights rounded
    to tenths make many), across beams that prune hard and barely."""
    texts = ["the small green ball on top of the blue cube", "a red cube to the left of the big ball",
             "the ball behind the small yellow cube on the table", "green cube"]  # fmt: skip
    lex = induce_lexicon(texts)
    rng = random.Random(seed)
    names = {f"lex:{e.id}" for es in lex.entries.values() for e in es} | {"skip", "rule:bare"}
    weights = {n: round(rng.gauss(0, 0.5), 1) for n in sorted(names)}
    for text in texts:
        toks = tokenize(text)
        lazy = ChartParser(lex, beam=beam).parse(toks, weights, k=20)
        full = _Exhaustive(lex, beam=beam).parse(toks, weights, k=20)
        assert [(p.term.key, p.score, p.tree) for p in lazy] == [(p.term.key, p.score, p.tree) for p in full]
        assert lazy


@pytest.mark.parametrize("text", ["small red ball", "ball on the cube", "red cube on the ball"])
def test_chart_matches_brute_force_enumeration(text):
    lex = induce_lexicon([text, "the big ball is on the red cube"])
    toks = list(tokenize(text))
    expected = _brute_force(lex, toks)
    # A wide beam and a heavy skip penalty: every full parse must be found, and rank above any skipping parse.
    parses = ChartParser(lex, beam=1000).parse(toks, {"skip": -100.0}, k=10000)
    full = {normalize(p.term) for p in parses if not p.skipped}
    assert full == expected
    assert expected


def test_the_keeps_its_presupposition_on_the_landmark():
    """No parse of LSP+det drops "the" or lets the landmark's words describe the referent."""
    text = "yellow cube on top of the red cube"
    lex = induce_lexicon([text], "lsp_det")
    parses = ChartParser(lex, beam=50).parse(tokenize(text), {"skip": -1.0}, k=500)
    terms = {str(p.term) for p in parses}
    assert "λx.∃y.yellow(x) ∧ cube(x) ∧ top-rel(x,y) ∧ the{y|red(y) ∧ cube(y)}" in terms
    for p in parses:
        assert "the{" in str(p.term), p.tree
        assert "red(x)" not in str(p.term), p.tree


@settings(max_examples=25, deadline=None, derandomize=True)
@given(weights=st.lists(st.integers(-10, 10), min_size=64, max_size=64), beam=st.integers(1, 6),
       text=st.sampled_from(["the small green ball on top of the blue cube", "a red cube to the left of the big ball",
                             "green cube"]))  # fmt: skip
def test_property_lazy_cells_equal_exhaustive_ranking(weights, beam, text):
    """The lazy chart against ranking every candidate, on weights hypothesis draws (tenths: many ties)."""
    lex = _property_lexicon()
    names = sorted({f"lex:{e.id}" for es in lex.entries.values() for e in es} | {"skip", "rule:bare"})
    w = {n: weights[i % len(weights)] / 10 for i, n in enumerate(names)}
    toks = tokenize(text)
    lazy = ChartParser(lex, beam=beam).parse(toks, w, k=20)
    full = _Exhaustive(lex, beam=beam).parse(toks, w, k=20)
    assert [(p.term.key, p.score, p.tree) for p in lazy] == [(p.term.key, p.score, p.tree) for p in full]


@functools.cache
def _property_lexicon() -> Lexicon:
    return induce_lexicon(["the small green ball on top of the blue cube", "a red cube to the left of the big ball",
                           "green cube"])  # fmt: skip


def test_an_adjective_before_a_relation_noun_names_the_relation():
    """"on the right side of" is right-rel (Stars2's people's phrasing; "right" is tagged ADJ, "side" NOUN), and
    an adjective before a plain noun still only describes it."""
    text = "the cone on the right side of the red cube"
    lex = induce_lexicon([text], "lsp_det")
    toks = tokenize(text)
    assert [t.pos for t in toks][4:6] == ["ADJ", "NOUN"]
    parses = ChartParser(lex, beam=50).parse(toks, {"skip": -1.0}, k=200)
    terms = {str(p.term) for p in parses}
    assert "λx.the{x|∃y.cone(x) ∧ right-rel(x,y) ∧ the{y|red(y) ∧ cube(y)}}" in terms
    plain = ChartParser(induce_lexicon(["the small cube"], "lsp_det")).parse(tokenize("the small cube"), {}, k=50)
    assert all("-rel" not in str(p.term) for p in plain)
