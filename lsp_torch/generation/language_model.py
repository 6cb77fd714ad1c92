"""The bigram language model p(z) of section IV, over lower-cased words.

``p(z) = p(z_1 | START) · Π p(z_i | z_{i-1}) · p(END | z_n)``, each conditional an interpolation of the bigram
relative frequency with an add-one unigram (Jelinek-Mercer), so an unseen bigram of known words keeps mass and
every distribution sums to one over the vocabulary, END and an unknown-word class.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence

__all__ = ["BigramLM", "START", "END", "UNK"]

START, END, UNK = "<s>", "</s>", "<unk>"


class BigramLM:
    """Fit on word sequences; ``logprob`` of a sequence, ``prob`` of one transition."""

    def __init__(self, sentences: Iterable[Sequence[str]], interpolation: float = 0.8) -> None:
        if not 0.0 <= interpolation < 1.0:
            raise ValueError(f"interpolation must be in [0, 1), got {interpolation}")
        self.lam = interpolation
        self.unigrams: Counter[str] = Counter()
        self.bigrams: Counter[tuple[str, str]] = Counter()
        self.context: Counter[str] = Counter()
        for sent in sentences:
            words = [START, *(w.lower() for w in sent), END]
            self.unigrams.update(words[1:])
            for a, b in zip(words, words[1:], strict=False):
                self.bigrams[(a, b)] += 1
                self.context[a] += 1
        self.vocab = sorted(w for w in self.unigrams if w != END)
        self._outcomes = len(self.unigrams) + 1  # known words, END, and UNK
        self._total = sum(self.unigrams.values())

    def _word(self, w: str) -> str:
        return w if w in self.unigrams else UNK

    def unigram(self, w: str) -> float:
        return (self.unigrams.get(self._word(w), 0) + 1) / (self._total + self._outcomes)

    def prob(self, prev: str, w: str) -> float:
        """p(w | prev); ``prev`` may be START, ``w`` may be END."""
        w = self._word(w)
        prev = prev if prev == START else self._word(prev)
        n = self.context.get(prev, 0)
        bigram = self.bigrams.get((prev, w), 0) / n if n else 0.0
        lam = self.lam if n else 0.0
        return lam * bigram + (1.0 - lam) * self.unigram(w)

    def logprob(self, words: Sequence[str]) -> float:
        seq = [START, *(w.lower() for w in words), END]
        return sum(math.log(self.prob(a, b)) for a, b in zip(seq, seq[1:], strict=False))

    def outcomes(self) -> list[str]:
        """Everything a conditional distribution ranges over (for checks that it sums to one)."""
        return [*self.vocab, END, UNK]
