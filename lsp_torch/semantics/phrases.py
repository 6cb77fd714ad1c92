"""The first noun phrase of a statement (Table II of the seed paper: "For constructions like 'this is X', we
extracted the first noun phrase of X"), from POS tags: the first maximal run of determiners, adjectives,
numbers and nouns that contains a noun."""

from __future__ import annotations

from collections.abc import Sequence

from lsp_torch.semantics.tokens import Token

__all__ = ["first_noun_phrase", "noun_phrases", "NP_TAGS"]

NP_TAGS = frozenset({"DET", "ADJ", "NOUN", "PROPN", "NUM"})
NOUN_TAGS = frozenset({"NOUN", "PROPN"})


def noun_phrases(tokens: Sequence[Token]) -> list[tuple[int, int]]:
    """``(start, end)`` of every maximal run of determiners, adjectives, numbers and nouns that holds a noun."""
    out = []
    start = 0
    for k, tok in enumerate([*tokens, None]):
        if tok is not None and tok.pos in NP_TAGS:
            continue
        if any(t.pos in NOUN_TAGS for t in tokens[start:k]):
            out.append((start, k))
        start = k + 1
    return out


def first_noun_phrase(tokens: Sequence[Token]) -> tuple[Token, ...]:
    """The first noun phrase, or the whole statement when no run contains a noun."""
    runs = noun_phrases(tokens)
    return tuple(tokens[runs[0][0] : runs[0][1]]) if runs else tuple(tokens)
