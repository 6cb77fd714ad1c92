"""A CKY chart parser over a CCG lexicon that returns the k best parses under a linear parse model.

Each chart item carries its category and its meaning (beta-reduced as it is built), so duplicates are merged by
meaning as the chart fills and each cell keeps the ``beam`` best items of each category. Any word may be
skipped (except those the lexicon marks unskippable), at a cost given by the ``skip`` features; skipping is how
multiword expressions ("on top of") and words without entries find a parse. Parse features (``f_prs``'s φ_prs):
the lexicon entries used, their kinds (``type:NOUN:N/N``: shared across words, so evidence about one noun
informs all), the combinators applied, and the words skipped (in all, and by POS tag). Every ``N`` item is also
raised to a bare noun phrase ``NP`` (the unary rule ``bare``: "on red cube" as well as "on the red cube").
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from lsp_torch.semantics.ccg import NP, PHRASES, RULES, Category, N, Rule
from lsp_torch.semantics.lexicon import LexEntry, Lexicon
from lsp_torch.semantics.logic import Term, normalize
from lsp_torch.semantics.tokens import Token

__all__ = ["Parse", "ChartParser", "SKIP", "DEFAULT_RULES", "entry_type"]

SKIP = "skip"
BARE = "bare"  # the unary rule N => NP
DEFAULT_RULES = ("forward_application", "backward_application")


@dataclass(frozen=True)
class _Item:
    category: Category
    term: Term
    score: float
    kind: str  # "lex" | "skip" | a rule name
    entry: LexEntry | None = None
    children: tuple[_Item, ...] = ()
    skipped: Token | None = None
    span: tuple[int, int] = (0, 0)


@dataclass(frozen=True)
class Parse:
    """One parse of an utterance: logical form, syntax tree and features."""

    category: Category
    term: Term
    score: float
    features: tuple[tuple[str, int], ...]
    tree: str
    skipped: tuple[int, ...]
    entries: tuple[LexEntry, ...]

    def feature_counts(self) -> dict[str, int]:
        return dict(self.features)


def _by_category(items: list[_Item]) -> dict[Category, list[_Item]]:
    out: dict[Category, list[_Item]] = {}
    for it in items:
        out.setdefault(it.category, []).append(it)
    return out


def entry_type(entry: LexEntry) -> str:
    """The feature shared by all entries of one kind (POS source and category), e.g. ``type:NOUN:N/N``."""
    return f"type:{entry.source}:{entry.category}"


def _walk(item: _Item, feats: Counter, skipped: list[int], entries: list[LexEntry]) -> str:
    if item.kind == "lex":
        assert item.entry is not None
        feats[f"lex:{item.entry.id}"] += 1
        feats[entry_type(item.entry)] += 1
        entries.append(item.entry)
        return f"[{item.entry.word} := {item.category}]"
    if item.kind == "skip":
        assert item.skipped is not None
        feats[SKIP] += 1
        feats[f"{SKIP}:{item.skipped.pos}"] += 1
        skipped.append(item.span[0])
        inner = _walk(item.children[0], feats, skipped, entries)
        return inner
    feats[f"rule:{item.kind}"] += 1
    if item.kind == BARE:
        return f"({_walk(item.children[0], feats, skipped, entries)} => NP)"
    parts = [_walk(c, feats, skipped, entries) for c in item.children]
    return f"({' '.join(parts)})"


class ChartParser:
    """CKY parsing with word skipping; ``parse`` returns up to ``k`` parses of category ``N`` or ``NP``, best
    first."""

    def __init__(self, lexicon: Lexicon, rules: Sequence[str] = DEFAULT_RULES, beam: int = 12) -> None:
        unknown = [r for r in rules if r not in RULES]
        if unknown:
            raise ValueError(f"unknown combinators {unknown}; known: {sorted(RULES)}")
        self.lexicon = lexicon
        self.rules: list[Rule] = [RULES[r] for r in rules]
        self.beam = beam
        self._keep: Callable[[Category, Term], bool] | None = None
        self._bare_bonus = 0.0
        # Meanings of combinations already built (terms are immutable), shared by every parse of this parser:
        # re-parsing a training set under new weights rebuilds nothing.
        self._memo: dict[tuple, Term] = {}
        self._categories: dict[tuple[str, Category, Category], Category | None] = {}

    def _category(self, rule: Rule, lc: Category, rc: Category) -> Category | None:
        key = (rule.name, lc, rc)
        if key not in self._categories:
            self._categories[key] = rule.category(lc, rc)
        return self._categories[key]

    def parse(
        self,
        tokens: Sequence[Token],
        weights: Mapping[str, float] | None = None,
        k: int = 10,
        keep: Callable[[Category, Term], bool] | None = None,
    ) -> list[Parse]:
        """The ``k`` best parses. ``keep``, when given, prunes by meaning: items it rejects leave the chart."""
        w = weights or {}
        self._keep = keep
        n = len(tokens)
        if n == 0:
            return []
        chart: dict[tuple[int, int], list[_Item]] = {}
        groups: dict[tuple[int, int], dict[Category, list[_Item]]] = {}
        rule_bonus = {r.name: w.get(f"rule:{r.name}", 0.0) for r in self.rules}
        self._bare_bonus = w.get(f"rule:{BARE}", 0.0)
        if len(self._memo) > 500_000:
            self._memo.clear()
        for i, tok in enumerate(tokens):
            items = [
                _Item(e.category, e.term, w.get(f"lex:{e.id}", 0.0) + w.get(entry_type(e), 0.0), "lex", entry=e,
                      span=(i, i + 1))
                for e in self.lexicon.lookup(tok)
            ]  # fmt: skip
            chart[(i, i + 1)] = self._prune(items)
            groups[(i, i + 1)] = _by_category(chart[(i, i + 1)])
        skip_cost = [
            (w.get(SKIP, 0.0) + w.get(f"{SKIP}:{t.pos}", 0.0)) if self.lexicon.skippable(t) else None for t in tokens
        ]
        for length in range(2, n + 1):
            for i in range(0, n - length + 1):
                j = i + length
                # Candidates are ranked by score before any meaning is built; meanings are built in rank order
                # until the cell holds ``beam`` distinct (category, meaning) items.
                cands: list[tuple[float, int, Category, Rule | None, _Item, _Item | None, int]] = []
                for m in range(i + 1, j):
                    lefts, rights = groups[(i, m)], groups[(m, j)]
                    for lc, litems in lefts.items():
                        for rc, ritems in rights.items():
                            for rule in self.rules:
                                cat = self._category(rule, lc, rc)
                                if cat is None:
                                    continue
                                bonus = rule_bonus[rule.name]
                                for left in litems:
                                    for right in ritems:
                                        cands.append((left.score + right.score + bonus, len(cands), cat, rule, left,
                                                      right, -1))  # fmt: skip
                # Skip the first or the last word of the span.
                for skip_at, inner in ((i, (i + 1, j)), (j - 1, (i, j - 1))):
                    cost = skip_cost[skip_at]
                    if cost is not None:
                        for it in chart[inner]:
                            cands.append((it.score + cost, len(cands), it.category, None, it, None, skip_at))
                cands.sort(key=lambda c: (-c[0], c[1]))
                chart[(i, j)] = self._fill(cands, tokens, (i, j))
                groups[(i, j)] = _by_category(chart[(i, j)])
        roots = [it for it in chart[(0, n)] if it.category in PHRASES]
        best: dict[Term, _Item] = {}
        for it in sorted(roots, key=lambda x: -x.score):
            key = normalize(it.term)
            if key not in best:
                best[key] = it
        out = []
        for it in sorted(best.values(), key=lambda x: -x.score)[:k]:
            feats: Counter = Counter()
            skipped: list[int] = []
            entries: list[LexEntry] = []
            tree = _walk(it, feats, skipped, entries)
            out.append(Parse(it.category, it.term, it.score, tuple(sorted(feats.items())), tree,
                             tuple(sorted(skipped)), tuple(entries)))  # fmt: skip
        return out

    def _fill(self, cands: list, tokens: Sequence[Token], span: tuple[int, int], lexical: bool = False) -> list[_Item]:
        """The best ``beam`` distinct items of each category, building meanings in rank order."""
        seen: set[tuple[Category, tuple]] = set()
        per_category: dict[Category, int] = {}
        out: list[_Item] = []
        for score, _, cat, rule, left, right, skip_at in cands:
            if per_category.get(cat, 0) >= self.beam:
                continue
            if lexical:
                item, term = left, left.term
            elif rule is None:
                term = left.term
                item = _Item(
                    cat, term, score, "skip", children=(left,), skipped=tokens[skip_at], span=(skip_at, skip_at + 1)
                )
            else:
                mkey = (rule.name, left.category, left.term, right.category, right.term)
                term = self._memo.get(mkey)
                if term is None:
                    term = rule.meaning(left.category, left.term, right.category, right.term)
                    self._memo[mkey] = term
                item = _Item(cat, term, score, rule.name, children=(left, right), span=span)
            key = (cat, term.key)
            if key in seen:
                continue
            seen.add(key)
            if self._keep is not None and not lexical and rule is not None and not self._keep(cat, term):
                continue
            per_category[cat] = per_category.get(cat, 0) + 1
            out.append(item)
            if cat == N and (NP, term.key) not in seen and per_category.get(NP, 0) < self.beam:
                seen.add((NP, term.key))
                per_category[NP] = per_category.get(NP, 0) + 1
                out.append(_Item(NP, term, score + self._bare_bonus, BARE, children=(item,), span=item.span))
        return out

    def _prune(self, items: list[_Item]) -> list[_Item]:
        ranked = sorted(enumerate(items), key=lambda x: (-x[1].score, x[0]))
        return self._fill(
            [(it.score, n, it.category, None, it, None, -1) for n, it in ranked], (), (0, 0), lexical=True
        )
