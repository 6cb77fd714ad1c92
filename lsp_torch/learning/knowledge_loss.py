"""The gold explanation's knowledge base as part of the structured loss.

LSP's hinge compares the best explanation consistent with the pointed-at object (the gold-constrained ILP) with
the best loss-augmented one, and the loss counts only the root's denotation. Where the two explanations agree on
a landmark ("the ball on the cube": both pick the same cube), the classifiers of the landmark's words get no
gradient, and the negatives the presuppositions imply ("the cube": every other object is not a cube) are never
taught. Here the loss also counts, with weight ``w``, every instance of a predicate the gold explanation
mentions on which the other explanation's knowledge base differs from the gold one (a predicate the other
parse does not mention stands at its own best, true where its score is positive, as in ``f_gnd``). Training
then moves every mentioned classifier toward the gold knowledge base with a margin: the landmark is a cube, and
because of "the" nothing else is; the target is a ball. It is the latent completion's loss of latent structural
SVMs; instances the gold problem leaves free stand at their score's sign and are only pushed further from zero,
so the evidence is in what the presuppositions and the pointing fix.

In the loss-augmented problem the Hamming term is linear: ``w·|x − g| = w·(1 − 2g)·x + w·g``, so it shifts the
scores of the mentioned slots, and a per-candidate constant keeps totals comparable across parses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["KnowledgeLoss"]


def _off_diagonal(e: int) -> np.ndarray:
    return ~np.eye(e, dtype=bool)


@dataclass(frozen=True)
class KnowledgeLoss:
    """The gold knowledge base of one instance and the weight of disagreeing with it."""

    weight: float
    cats: dict[str, np.ndarray]  # category predicate -> [E] 0/1
    rels: dict[str, np.ndarray]  # relation predicate -> [E, E] 0/1 (the diagonal is not an instance)
    cat_scores: dict[str, np.ndarray]  # the same predicates' classifier scores on the scene
    rel_scores: dict[str, np.ndarray]

    @classmethod
    def of(cls, cat_slots: Sequence[str], rel_slots: Sequence[str], categories: np.ndarray, relations: np.ndarray,
           cat_scores: np.ndarray, rel_scores: np.ndarray, weight: float) -> KnowledgeLoss:  # fmt: skip
        """From the gold decision's slots, its 0/1 instances (``Solution.categories``/``relations``) and the
        slots' scores (``[S_c, E]``, ``[S_r, E, E]``)."""
        return cls(weight, {p: np.round(categories[i]) for i, p in enumerate(cat_slots)},
                   {p: np.round(relations[i]) for i, p in enumerate(rel_slots)},
                   {p: cat_scores[i] for i, p in enumerate(cat_slots)},
                   {p: rel_scores[i] for i, p in enumerate(rel_slots)})  # fmt: skip

    def _free_terms(self, mentioned_cats: set[str], mentioned_rels: set[str]) -> float:
        """The loss of gold predicates a parse does not mention: they stand at their own best."""
        total = 0.0
        for p, g in self.cats.items():
            if p not in mentioned_cats:
                total += float(np.abs((self.cat_scores[p] > 0) - g).sum())
        for p, g in self.rels.items():
            if p not in mentioned_rels:
                total += float((np.abs((self.rel_scores[p] > 0) - g) * _off_diagonal(g.shape[0])).sum())
        return self.weight * total

    def adjust(self, cats: Sequence[str], rels: Sequence[str], cs: np.ndarray, rs: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, float]:  # fmt: skip
        """One candidate's slot scores with the loss folded in, and the constant that makes ``objective − free
        value + constant`` its ``f + Δ``."""
        w = self.weight
        cs2, rs2 = cs.copy(), rs.copy()
        const = 0.0
        for i, p in enumerate(cats):
            g = self.cats.get(p)
            if g is not None:
                cs2[i] = cs[i] + w * (1 - 2 * g)
                const += float((w * g - np.clip(cs[i], 0, None) + np.clip(cs2[i], 0, None)).sum())
        for i, p in enumerate(rels):
            g = self.rels.get(p)
            if g is not None:
                rs2[i] = rs[i] + w * (1 - 2 * g)
                off = _off_diagonal(g.shape[0])
                const += float(((w * g - np.clip(rs[i], 0, None) + np.clip(rs2[i], 0, None)) * off).sum())
        return cs2, rs2, const + self._free_terms(set(cats), set(rels))

    def delta(self, cats: Sequence[str], rels: Sequence[str], categories: np.ndarray, relations: np.ndarray
              ) -> float:  # fmt: skip
        """``w`` times the instances of gold predicates on which a decision's knowledge base differs."""
        total = 0.0
        for i, p in enumerate(cats):
            g = self.cats.get(p)
            if g is not None:
                total += float(np.abs(np.round(categories[i]) - g).sum())
        for i, p in enumerate(rels):
            g = self.rels.get(p)
            if g is not None:
                total += float((np.abs(np.round(relations[i]) - g) * _off_diagonal(g.shape[0])).sum())
        return self.weight * total + self._free_terms(set(cats), set(rels))
