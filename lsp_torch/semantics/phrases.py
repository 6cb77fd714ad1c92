"""The first noun phrase of a statement (Table II of the seed paper: "For constructions like 'this is X', we
extracted the first noun phrase of X"), from POS tags: the first maximal run of determiners, adjectives,
numbers and nouns that contains a noun."""

from __future__ import annotations

from collections.abc import Sequence

from lsp_torch.semantics.tokens import Token

__all__ = ["first_noun_phrase", "NP_TAGS"]

NP_TAGS = frozenset({"DET", "ADJ", "NOUN", "PROPN", "NUM"})
NOUN_TAGS = frozenset({"NOUN", "PROPN"})


def first_noun_phrase(tokens: Sequence[Token]) -> tuple[Token, ...]:
    """The first noun phrase, or the whole statement when no run contains a noun."""
    run: list[Token] = []
    for tok in [*tokens, None]:
        if tok is not None and tok.pos in NP_TAGS:
            run.append(tok)
            continue
        if any(t.pos in NOUN_TAGS for t in run):
            return tuple(run)
        run = []
    return tuple(tokens)
