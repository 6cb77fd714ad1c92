import torch

from lsp_torch.evaluation.oracle import denotes_exactly
from lsp_torch.semantics.chart import ChartParser
from lsp_torch.semantics.graph import BoolKB
from lsp_torch.semantics.lexicon import Lexicon, induce_lexicon
from lsp_torch.semantics.notation import from_string
from lsp_torch.semantics.tokens import tokenize

SENTENCES = ["the small green ball on top of the blue cube", "there is a mug on the table", "this is the green book"]


def _terms(lex: Lexicon, word: str) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for e in lex.lookup(tokenize(word)[0]):
        out.setdefault(str(e.category), set()).add(str(e.term))
    return out


def test_induction_creates_predicates_by_pos():
    lex = induce_lexicon(SENTENCES)
    assert {"ball", "cube", "green", "small", "mug", "table", "book"} <= lex.categories
    assert {"on-rel", "top-rel"} <= lex.relations
    assert "the" not in lex.categories and "be" not in lex.categories
    ball = _terms(lex, "ball")
    assert ball["N"] == {"λx.ball(x)"}
    assert ball["(N\\N)/NP"] == {"λf.λg.λx.∃y.g(x) ∧ ball-rel(x,y) ∧ f(y)"}
    assert _terms(lex, "green")["N/N"] == {"λf.λx.green(x) ∧ f(x)"}
    assert "λf.λg.λx.∃y.g(x) ∧ on-rel(x,y) ∧ f(y)" in _terms(lex, "on")["(N\\N)/NP"]


def test_forms_of_be_are_identities():
    lex = induce_lexicon(SENTENCES)
    assert _terms(lex, "is")["N/N"] == {"λf.f"}
    assert from_string("λr:<<e,t>,<e,t>>.r") in {e.term for e in lex.lookup(tokenize("is")[0])}


def test_determiners_lsp_vs_lsp_det():
    lsp = induce_lexicon(SENTENCES, "lsp")
    det = induce_lexicon(SENTENCES, "lsp_det")
    assert _terms(lsp, "the")["NP/N"] == {"λf.f"} and _terms(lsp, "a")["NP/N"] == {"λf.f"}
    assert _terms(det, "the")["NP/N"] == {"λf.λx.the{x|f(x)}"}
    assert _terms(det, "a")["NP/N"] == {"λf.λx.a{x|f(x)}"}
    assert "N/N" not in _terms(det, "the") and "(N\\N)/(N\\N)" not in _terms(det, "the")
    assert not det.skippable(tokenize("the")[0]) and lsp.skippable(tokenize("the")[0])
    # Only the determiner entries differ.
    assert lsp.categories == det.categories and lsp.relations == det.relations


def test_lemmas_name_predicates_and_unseen_forms_fall_back_to_lemma():
    lex = induce_lexicon(["the smaller boxes"])
    assert "small" in lex.categories and "box" in lex.categories
    assert {str(e.term) for e in lex.lookup(tokenize("box")[0])} >= {"λx.box(x)"}


def test_rare_tags_are_dropped():
    texts = ["the green one"] * 9 + ["I like the green of the ball"]  # "green" an adjective 9 times, a noun once
    sources = {share: {e.source for e in induce_lexicon(texts, min_tag_share=share).entries["green"]}
               for share in (0.0, 0.2)}  # fmt: skip
    assert sources[0.0] == {"ADJ", "NOUN"}  # the tagger saw both, so the test can tell kept from dropped
    assert sources[0.2] == {"ADJ"}


def test_json_round_trip():
    lex = induce_lexicon(SENTENCES, "lsp_det")
    back = Lexicon.from_json(lex.to_json())
    assert back.stats() == lex.stats()
    assert back.unskippable == lex.unskippable
    for word in ("the", "ball", "on"):
        tok = tokenize(word)[0]
        assert {e.id for e in back.lookup(tok)} == {e.id for e in lex.lookup(tok)}


def test_left_stays_left_where_the_tagger_reads_the_verb_leave():
    (left,) = [t for t in tokenize("the cube left of the ball") if t.text == "left"]
    assert left.pos == "VERB"  # the tagger's reading that used to become the predicate "leave"
    assert left.lemma == "left"
    verbs = [t.lemma for t in tokenize("the ball sitting on the cube lying by the box") if t.pos == "VERB"]
    assert verbs == ["sit", "lie"]
    lex = induce_lexicon(["the cube left of the ball", "the ball to the left of the cube"])
    assert "left-rel" in lex.relations and not any(p.startswith("leave") for p in lex.relations | lex.categories)


def test_a_place_word_reads_as_a_location_only_when_asked():
    """"the cube on the right" among two cubes and a ball on the far right: LSP+det without locations can only
    read "the right" as a landmark (so "on" is taught on whatever "right" picks); with them, the right cube."""
    texts = ["the cube on the right", "the ball on the cube"]
    kb = BoolKB(3, categories={"cube": torch.tensor([True, True, False]), "ball": torch.tensor([False, False, True]),
                               "right": torch.tensor([False, True, False])},
                relations={"on-rel": torch.zeros(3, 3, dtype=torch.bool)})  # fmt: skip
    found = {}
    for locations in (False, True):
        lex = induce_lexicon(texts, "lsp_det", locations=locations)
        parses = ChartParser(lex).parse(tokenize(texts[0]), {"skip": -1.0}, k=10)
        found[locations] = {str(p.term) for p in parses}
        assert not any(denotes_exactly(p.term, kb, 0, "literal") for p in parses)
        assert any(denotes_exactly(p.term, kb, 1, "literal") for p in parses) == locations
        landmark = ChartParser(lex).parse(tokenize(texts[1]), {"skip": -1.0}, k=10)
        assert "λx.the{x|∃y.ball(x) ∧ on-rel(x,y) ∧ the{y|cube(y)}}" in {str(p.term) for p in landmark}
    assert "λx.the{x|cube(x) ∧ right(x)}" in found[True] - found[False]
    assert all("on-rel" in t for t in found[False] if "right" in t)
    lex = induce_lexicon(texts, "lsp_det", locations=True)
    assert Lexicon.from_json(lex.to_json()).locations
    assert {e.id for e in Lexicon.from_json(lex.to_json()).entries["right"]} == {e.id for e in lex.entries["right"]}
