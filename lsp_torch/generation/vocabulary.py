"""What generation may say, read off a fold's training utterances and lexicon.

Nouns and adjectives are words the tagger mostly gives those tags and the lexicon maps to a category predicate.
Relation phrases are the spans people put between a target's head noun and the landmark's determiner ("in front
of", "to the right of", "on top of", "next to"), kept when they contain a word with a relation predicate and
do not end inside a longer phrase ("to" of "to the left of" is not one): section IV builds them by wrapping the
lexicon's relation words in prepositions, and the training text says which wrappings people use.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from lsp_torch.semantics.lexicon import RELATION_SUFFIX, Lexicon, predicates_of
from lsp_torch.semantics.tokens import Token

__all__ = ["Vocabulary", "build_vocabulary"]

NOUN_TAGS = ("NOUN", "PROPN")
HEAD_MODIFIERS = ("ADJ", "NUM", "ADV")
MODIFIER_TAGS = ("ADJ", "PROPN")  # the tagger calls a colour before a noun PROPN in fragments ("small red ball")
MAX_RELATION_SPAN = 4


@dataclass
class Vocabulary:
    """Word classes and relation phrases with their training counts, and a token for every word used."""

    nouns: dict[str, str]  # word -> category predicate
    adjectives: dict[str, str]
    relation_phrases: list[tuple[tuple[str, ...], int]]  # most frequent first
    tokens: dict[str, Token]

    def token(self, word: str) -> Token:
        return self.tokens.get(word, Token(word, word, "X"))


def _category_predicate(lexicon: Lexicon, tok: Token, category: str) -> str | None:
    for e in lexicon.lookup(tok):
        if str(e.category) == category:
            preds = [p.name for p in predicates_of(e.term) if not p.name.endswith(RELATION_SUFFIX)]
            if len(preds) == 1:
                return preds[0]
    return None


def _has_relation(lexicon: Lexicon, tok: Token) -> bool:
    return any(p.name.endswith(RELATION_SUFFIX) for e in lexicon.lookup(tok) for p in predicates_of(e.term))


def _retag(lexicon: Lexicon, toks: Sequence[Token]) -> list[Token]:
    """The tokens with a word the tagger called AUX but the lexicon knows as a noun retagged NOUN: in fragments
    the tagger reads "the blue can" as DET NOUN AUX."""
    return [Token(t.text, t.lemma, "NOUN") if t.pos == "AUX" and _category_predicate(lexicon, t, "N") else t
            for t in toks]  # fmt: skip


def _landmark_head(toks: Sequence[Token], start: int) -> int | None:
    """Index of the head noun of the noun phrase that starts at ``start`` (after its determiner): the last of
    its nouns ("cube" of "the right hand cube", "red" tagged PROPN in "the red cube")."""
    i = start
    while i < len(toks) and toks[i].pos in HEAD_MODIFIERS:
        i += 1
    if i >= len(toks) or toks[i].pos not in NOUN_TAGS:
        return None
    while i + 1 < len(toks) and toks[i + 1].pos in NOUN_TAGS:
        i += 1
    return i


NP_TAGS = ("DET", *HEAD_MODIFIERS, *NOUN_TAGS)
CONTENT_TAGS = (*HEAD_MODIFIERS, *NOUN_TAGS)


def _referent_phrase(toks: Sequence[Token]) -> tuple[int, int]:
    """(start, end) of the utterance's first noun phrase, the one for the object pointed at ("the small red ball"
    of "the small red ball on top of ...", "an orange bottle" of "there is an orange bottle on the table");
    (0, 0) if none."""
    i = 0
    while i < len(toks):
        if toks[i].pos not in NP_TAGS:
            i += 1
            continue
        j = i
        while j < len(toks) and toks[j].pos in NP_TAGS:
            j += 1
        end = j
        while end > i and toks[end - 1].pos not in NOUN_TAGS:
            end -= 1
        if end > i:
            return i, end
        if j < len(toks) and toks[j].text.lower() == "of":
            return 0, 0  # a partitive: "smaller of the green cubes" names no referent by a noun
        i = j
    return 0, 0


#: Word counts per role: every analysis, noun-phrase heads, referent heads, modifiers, relation phrase spans.
_RoleCounts = tuple[dict[str, Counter[Token]], dict[str, Counter[Token]], Counter[str], dict[str, Counter[Token]],
                    Counter[tuple[str, ...]]]


def build_vocabulary(
    utterances: Sequence[Sequence[Token]],
    lexicon: Lexicon,
    min_count: int = 2,
    max_relation_phrases: int = 20,
    min_relation_count: int = 5,
) -> Vocabulary:
    """Nouns are the heads of the noun phrases people wrote (the referent's, the first, and the landmark's after a
    relation phrase) that also head the referent's, the phrase for the object pointed at, ``min_count`` times ("hand"
    of "on the left hand side" names no object); adjectives are the modifiers before them. Both need a
    category predicate in the lexicon, looked up (and later generated) with the tag the word had in that role;
    "can", which the tagger mostly calls AUX in fragments ("the blue can"), counts as the noun the lexicon
    knows."""
    analyses, heads, referents, modifiers, spans = _count_roles(utterances, lexicon)
    tokens = {w: c.most_common(1)[0][0] for w, c in analyses.items()}

    def mostly(role: dict[str, Counter[Token]], w: str) -> bool:
        """Seen ``min_count`` times in the role, and in it at least half the times it was tagged a content word:
        "right" heads "the one on the right" now and then, but mostly sits inside "to the right of"."""
        n = sum(role[w].values())
        content = sum(c for t, c in analyses[w].items() if t.pos in CONTENT_TAGS)
        return n >= min_count and 2 * n >= content

    def in_role(role: dict[str, Counter[Token]], w: str) -> Token:
        return role[w].most_common(1)[0][0]

    nouns = {w: p for w in heads
             if mostly(heads, w) and referents[w] >= min_count
             and (p := _category_predicate(lexicon, in_role(heads, w), "N"))}  # fmt: skip
    adjectives = {w: p for w in modifiers
                  if mostly(modifiers, w)
                  and (p := _category_predicate(lexicon, in_role(modifiers, w), "N/N"))}  # fmt: skip
    tokens |= {w: in_role(heads, w) for w in nouns} | {w: in_role(modifiers, w) for w in adjectives}
    phrases = [(p, n) for p, n in spans.most_common() if n >= min_relation_count][:max_relation_phrases]
    return Vocabulary(nouns, adjectives, phrases, tokens)


def _count_roles(utterances: Sequence[Sequence[Token]], lexicon: Lexicon) -> _RoleCounts:
    """How often each word was seen at all, as a noun phrase's head, as the referent's head and as a modifier,
    and how often each relation phrase was seen between a referent and a landmark."""
    analyses: dict[str, Counter[Token]] = defaultdict(Counter)
    heads: dict[str, Counter[Token]] = defaultdict(Counter)
    referents: Counter[str] = Counter()
    modifiers: dict[str, Counter[Token]] = defaultdict(Counter)
    spans: Counter[tuple[str, ...]] = Counter()

    def noun_phrase(np_toks: Sequence[Token]) -> None:
        heads[np_toks[-1].text.lower()][np_toks[-1]] += 1
        for t in np_toks[:-1]:
            if t.pos in MODIFIER_TAGS:
                modifiers[t.text.lower()][t] += 1

    for toks in (_retag(lexicon, u) for u in utterances):
        for t in toks:
            analyses[t.text.lower()][t] += 1
        start, i = _referent_phrase(toks)
        if not i or (i < len(toks) and toks[i].text.lower() == "of"):
            continue  # no noun phrase, or it names a part ("ontop of", "the front of")
        noun_phrase(toks[start:i])
        referents[toks[i - 1].text.lower()] += 1
        for j in range(i + 1, min(len(toks), i + MAX_RELATION_SPAN + 1)):
            if toks[j].pos != "DET" or toks[i].pos in NP_TAGS:
                continue
            head = _landmark_head(toks, j + 1)
            if head is None:
                continue
            if head + 1 < len(toks) and toks[head + 1].text.lower() == "of":
                continue  # "the left of ...": the span ends inside a longer relation phrase
            if any(_has_relation(lexicon, t) for t in toks[i:j]):
                spans[tuple(t.text.lower() for t in toks[i:j])] += 1
                noun_phrase(toks[j + 1 : head + 1])
                break
    return analyses, heads, referents, modifiers, spans
