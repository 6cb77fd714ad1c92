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

import heapq
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

from lsp_torch.semantics.ccg import NP, PHRASES, RULES, Category, Rule
from lsp_torch.semantics.lexicon import LexEntry, Lexicon
from lsp_torch.semantics.logic import Term, normalize
from lsp_torch.semantics.tokens import Token

__all__ = ["Parse", "ChartParser", "SKIP", "DEFAULT_RULES", "entry_type"]

SKIP = "skip"
BARE = "bare"  # the unary rule N => NP
DEFAULT_RULES = ("forward_application", "backward_application")
#: Meanings of combinations already built, shared by every parser of the process (terms are immutable and a
#: rule's meaning depends on nothing else): re-parsing under new weights, or the next fold's parser in the same
#: worker, rebuilds nothing it has seen.
_MEANINGS: dict[tuple, Term] = {}
MEANINGS_MAX = 500_000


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


class _Grid(NamedTuple):
    """One way of building a chart cell: the candidates ``lefts[a]`` (combined with ``rights[b]`` by ``rule``;
    no ``rights`` for a word's entries or a skipped end word) in score order along each axis, with their
    tie-breaking positions, the rule's or skip's score ``bonus``, the heap key ``prefix`` of this way, and the
    skipped word's index (-1: none)."""

    cat: Category
    rule: Rule | None
    lefts: list[_Item]
    rights: list[_Item] | None
    lpos: list[int]
    rpos: list[int] | None
    bonus: float
    prefix: tuple
    skip_at: int


#: A heap entry: ``(-score, grid prefix, left position, right position, grid index, a, b)``; the order of the
#: first four fields is the order of exhaustive enumeration, so ties fall as sorting every candidate would.
_Corner = tuple[float, tuple, object, object, int, int, int]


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


_Group = tuple[Category, list[_Item], list[int]]


def _by_category(items: list[_Item]) -> dict[str, _Group]:
    """A cell's items grouped by category (keyed by its printed form: string keys hash and compare in C), each
    group best first with the items' positions in the cell (ties in cell order)."""
    out: dict[str, tuple[Category, list[int]]] = {}
    for n, it in enumerate(items):
        got = out.get(it.category.text)
        if got is None:
            out[it.category.text] = (it.category, [n])
        else:
            got[1].append(n)
    groups: dict[str, _Group] = {}
    for text, (cat, pos) in out.items():
        pos.sort(key=lambda n: (-items[n].score, n))
        groups[text] = (cat, [items[n] for n in pos], pos)
    return groups


def entry_type(entry: LexEntry) -> str:
    """The feature shared by all entries of one kind (POS source and category), e.g. ``type:NOUN:N/N``."""
    return entry.type_feature


def _walk(item: _Item, feats: Counter, skipped: list[int], entries: list[LexEntry]) -> str:
    if item.kind == "lex":
        assert item.entry is not None
        feats[item.entry.lex_feature] += 1
        feats[item.entry.type_feature] += 1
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
        self._combos: dict[tuple[str, str], tuple[tuple[Rule, Category], ...]] = {}
        self._pairs: dict[tuple[tuple[str, ...], tuple[str, ...]], list[tuple]] = {}

    def _combinations(self, lc: Category, rc: Category) -> tuple[tuple[Rule, Category], ...]:
        """The rules that combine ``lc`` with ``rc``, with their result categories (in rule order)."""
        key = (lc.text, rc.text)
        got = self._combos.get(key)
        if got is None:
            got = tuple((r, cat) for r in self.rules if (cat := r.category(lc, rc)) is not None)
            self._combos[key] = got
        return got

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
        groups: dict[tuple[int, int], dict[str, _Group]] = {}
        rule_bonus = {r.name: w.get(f"rule:{r.name}", 0.0) for r in self.rules}
        self._bare_bonus = w.get(f"rule:{BARE}", 0.0)
        if len(_MEANINGS) > MEANINGS_MAX:
            _MEANINGS.clear()
        for i, tok in enumerate(tokens):
            items = [
                _Item(e.category, e.term, w.get(e.lex_feature, 0.0) + w.get(e.type_feature, 0.0), "lex", entry=e,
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
                chart[(i, j)] = self._fill(*self._cubes(groups, chart, skip_cost, rule_bonus, i, j), tokens, (i, j))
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

    def _cubes(
        self,
        groups: dict[tuple[int, int], dict[str, _Group]],
        chart: dict[tuple[int, int], list[_Item]],
        skip_cost: list[float | None],
        rule_bonus: dict[str, float],
        i: int,
        j: int,
    ) -> tuple[list[_Corner], list[_Grid]]:
        """The ways of building cell (i, j), each a grid of candidates sorted along its axes (a split, two
        categories and a rule; or a skipped end word and a category), as a heap of their best corners and the
        grids themselves. Heap keys break score ties in the order of exhaustive enumeration (split, left and
        right category, rule, left and right item), so lazy expansion fills the cell as sorting every candidate
        would."""
        heap: list[_Corner] = []
        cubes: list[_Grid] = []
        for m in range(i + 1, j):
            lefts, rights = groups[(i, m)], groups[(m, j)]
            for ltext, rtext, lci, rci, rule_i, rule, cat in self._pairings(lefts, rights):
                _, litems, lpos = lefts[ltext]
                _, ritems, rpos = rights[rtext]
                bonus = rule_bonus[rule.name]
                prefix = (0, m, lci, rci, rule_i)
                heap.append((-(litems[0].score + ritems[0].score + bonus), prefix, lpos[0], rpos[0], len(cubes), 0, 0))
                cubes.append(_Grid(cat, rule, litems, ritems, lpos, rpos, bonus, prefix, -1))
        for side, (skip_at, inner) in enumerate(((i, (i + 1, j)), (j - 1, (i, j - 1)))):
            cost = skip_cost[skip_at]
            if cost is None:
                continue
            for cat, items, pos in _by_category(chart[inner]).values():
                prefix = (1, side)
                heap.append((-(items[0].score + cost), prefix, pos[0], 0, len(cubes), 0, 0))
                cubes.append(_Grid(cat, None, items, None, pos, None, cost, prefix, skip_at))
        heapq.heapify(heap)
        return heap, cubes

    def _pairings(self, lefts: dict[str, _Group], rights: dict[str, _Group]) -> list[tuple]:
        """``(left category, right category, their positions, rule index, rule, result)`` for every rule that
        combines a category of ``lefts`` with one of ``rights`` (cached by the cells' category lists, which recur
        across spans and utterances)."""
        key = (tuple(lefts), tuple(rights))
        got = self._pairs.get(key)
        if got is None:
            got = [
                (lc.text, rc.text, lci, rci, rule_i, rule, cat)
                for lci, (lc, _, _) in enumerate(lefts.values())
                for rci, (rc, _, _) in enumerate(rights.values())
                for rule_i, (rule, cat) in enumerate(self._combinations(lc, rc))
            ]
            self._pairs[key] = got
        return got

    def _fill(self, heap: list[_Corner], cubes: list[_Grid], tokens: Sequence[Token], span: tuple[int, int]
              ) -> list[_Item]:  # fmt: skip
        """The best ``beam`` distinct items of each category, taking candidates best first from the grids and
        building meanings in that order; a grid whose category is full is dropped."""
        seen: set[tuple[str, Term]] = set()
        per_category: dict[str, int] = {}
        out: list[_Item] = []
        beam, memo, keep = self.beam, _MEANINGS, self._keep
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            neg, _, _, _, cube, a, b = pop(heap)
            cat, rule, lefts, rights, lpos, rpos, bonus, prefix, skip_at = cubes[cube]
            ctext = cat.text
            if per_category.get(ctext, 0) >= beam:
                continue
            left = lefts[a]
            if rights is None:  # a lexical or skip grid: one axis
                if a + 1 < len(lefts):
                    push(heap, (-(lefts[a + 1].score + bonus), prefix, lpos[a + 1], 0, cube, a + 1, 0))
                term = left.term
            else:
                right = rights[b]
                if b == 0 and a + 1 < len(lefts):
                    push(heap, (-(lefts[a + 1].score + right.score + bonus), prefix, lpos[a + 1], rpos[0], cube,
                                a + 1, 0))  # fmt: skip
                if b + 1 < len(rights):
                    push(heap, (-(left.score + rights[b + 1].score + bonus), prefix, lpos[a], rpos[b + 1], cube, a,
                                b + 1))  # fmt: skip
                mkey = (rule.name, left.category.text, left.term, right.category.text, right.term)
                term = memo.get(mkey)
                if term is None:
                    term = rule.meaning(left.category, left.term, right.category, right.term)
                    memo[mkey] = term
            key = (ctext, term)
            if key in seen:
                continue
            seen.add(key)
            if keep is not None and rule is not None and not keep(cat, term):
                continue
            if rights is not None:  # items are built only once they are kept
                item = _Item(cat, term, -neg, rule.name, children=(left, right), span=span)
            elif skip_at < 0:
                item = left
            else:
                item = _Item(cat, term, -neg, "skip", children=(left,), skipped=tokens[skip_at],
                             span=(skip_at, skip_at + 1))  # fmt: skip
            per_category[ctext] = per_category.get(ctext, 0) + 1
            out.append(item)
            if ctext == "N" and ("NP", term) not in seen and per_category.get("NP", 0) < beam:
                seen.add(("NP", term))
                per_category["NP"] = per_category.get("NP", 0) + 1
                out.append(_Item(NP, term, item.score + self._bare_bonus, BARE, children=(item,), span=item.span))
        return out

    def _prune(self, items: list[_Item]) -> list[_Item]:
        """A word's entries, the best ``beam`` of each category."""
        heap: list[_Corner] = []
        cubes: list[_Grid] = []
        for cat, group, pos in _by_category(items).values():
            heap.append((-group[0].score, (), pos[0], 0, len(cubes), 0, 0))
            cubes.append(_Grid(cat, None, group, None, pos, None, 0.0, (), -1))
        heapq.heapify(heap)
        return self._fill(heap, cubes, (), (0, 0))
