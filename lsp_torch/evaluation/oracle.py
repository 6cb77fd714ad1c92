"""Oracle checks of the language side (Foundations issue, item 7), before any learning.

On gold knowledge bases (``gold.py``) each description is parsed into its k best parses; the description counts
as covered when it has a parse, and as correct when some parse in the beam denotes exactly the target. The
chart prunes by meaning: a noun phrase that denotes nothing in the scene leaves the chart (``prune``), so the
beam holds parses that can refer rather than junk combinations of induced entries. With
determiners (LSP+det's lexicon) a parse must also meet its presuppositions, under the literal reading of
"the" (and, reported beside it, the relational reading).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import torch

from lsp_torch.data.corpus import Corpus, Example
from lsp_torch.data.gold import GoldLexicon, gold_kb
from lsp_torch.semantics.ccg import PHRASES, Category
from lsp_torch.semantics.chart import ChartParser
from lsp_torch.semantics.graph import BoolKB, CompileError, compile_graph, evaluate, evaluate_choices
from lsp_torch.semantics.lexicon import NOUN_CATEGORIES, Lexicon, induce_lexicon
from lsp_torch.semantics.logic import Term
from lsp_torch.semantics.tokens import tokenize_many

__all__ = ["OracleResult", "oracle_check", "denotes_exactly"]


def nonempty_on(kb: BoolKB) -> Callable[[Category, Term], bool]:
    """A chart filter that drops noun phrases denoting nothing in ``kb`` (pruning by meaning)."""

    def keep(cat: Category, term: Term) -> bool:
        if cat not in PHRASES:
            return True
        try:
            graph = compile_graph(term)
        except CompileError:
            return True
        return bool(evaluate(graph, kb).denotation.any())

    return keep


def denotes_exactly(parse_term, kb: BoolKB, target: int, reading: str | None) -> bool:  # type: ignore[no-untyped-def]
    """Whether some reading of the parse denotes exactly ``{target}`` (with presuppositions when ``reading``)."""
    try:
        graph = compile_graph(parse_term)
    except CompileError:
        return False
    want = torch.zeros(kb.num_entities, dtype=torch.bool)
    want[target] = True
    for ev in evaluate_choices(graph, kb, reading or "literal"):
        if reading is not None and not ev.presuppositions_hold:
            continue
        if torch.equal(ev.denotation, want):
            return True
    return False


@dataclass
class OracleResult:
    parse_coverage: float
    accuracy: float
    accuracy_relational: float
    accuracy_det: float
    accuracy_det_relational_reading: float
    lexicon: dict[str, int]
    failures: list[dict]

    def as_report(self) -> dict:
        return {
            "oracle": {
                "parse_coverage": self.parse_coverage,
                "accuracy": self.accuracy,
                "accuracy_relational": self.accuracy_relational,
                "accuracy_det": self.accuracy_det,
                "accuracy_det_relational_reading": self.accuracy_det_relational_reading,
            },
            "lexicon": self.lexicon,
            "failures": self.failures,
        }


def _kbs(corpus: Corpus, lexicon: Lexicon, gold: GoldLexicon) -> dict[str, BoolKB]:
    cats, rels = lexicon.predicate_words()
    return {sid: gold_kb(scene, gold, cats, rels) for sid, scene in corpus.scenes.items()}


def oracle_check(
    corpus: Corpus,
    gold: GoldLexicon,
    k: int = 10,
    beam: int = 12,
    weights: Mapping[str, float] | None = None,
    rules: tuple[str, ...] = ("forward_application", "backward_application"),
    prune: bool = True,
    min_tag_share: float = 0.2,
    noun_categories: tuple[str, ...] = NOUN_CATEGORIES,
    locations: bool = False,
) -> OracleResult:
    """Run the oracle checks over every description of ``corpus``."""
    texts = [e.text for e in corpus.examples]
    tokens = tokenize_many(texts)
    lex = {mode: induce_lexicon(texts, mode, min_tag_share, noun_categories, locations) for mode in ("lsp", "lsp_det")}
    kbs = {mode: _kbs(corpus, lex[mode], gold) for mode in lex}
    parsers = {mode: ChartParser(lex[mode], rules=rules, beam=beam) for mode in lex}
    covered = correct = correct_rel = n_rel = correct_det = correct_det_rr = 0
    failures: list[dict] = []
    for ex, toks in zip(corpus.examples, tokens, strict=True):
        target = corpus.scene_of(ex).object_index(ex.target)
        parses = parsers["lsp"].parse(toks, weights, k=k, keep=nonempty_on(kbs["lsp"][ex.scene_id]) if prune else None)
        covered += bool(parses)
        ok = any(denotes_exactly(p.term, kbs["lsp"][ex.scene_id], target, None) for p in parses)
        correct += ok
        if ex.relational:
            n_rel += 1
            correct_rel += ok
        kb = kbs["lsp_det"][ex.scene_id]
        det_parses = parsers["lsp_det"].parse(toks, weights, k=k, keep=nonempty_on(kb) if prune else None)
        ok_det = any(denotes_exactly(p.term, kb, target, "literal") for p in det_parses)
        correct_det += ok_det
        correct_det_rr += any(denotes_exactly(p.term, kb, target, "relational") for p in det_parses)
        if not ok:
            failures.append(_failure(ex, parses))
    n = max(len(corpus.examples), 1)
    return OracleResult(
        parse_coverage=covered / n,
        accuracy=correct / n,
        accuracy_relational=correct_rel / max(n_rel, 1),
        accuracy_det=correct_det / n,
        accuracy_det_relational_reading=correct_det_rr / n,
        lexicon=lex["lsp_det"].stats(),
        failures=failures,
    )


def _failure(ex: Example, parses: list) -> dict:  # type: ignore[type-arg]
    return {"row": ex.row, "scene": ex.scene_id, "text": ex.text, "best_parses": [str(p.term) for p in parses[:3]]}
