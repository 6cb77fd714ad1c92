"""The two scored parts of LSP (eq. 1): ``f_gnd`` (perceptual classifiers) and ``f_prs`` (the parse scorer)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import torch
from torch import nn

__all__ = ["Grounding", "ParseScorer"]


class Grounding(nn.Module):
    """One linear classifier per category predicate over φ_cat(e) and per relation predicate over φ_rel(e1,e2).

    ``forward(cat [E, D_cat], rel [E, E, D_rel]) -> ([C, E], [R, E, E])``: the score of every instance of every
    predicate on a scene, in two matrix products.
    """

    def __init__(
        self,
        categories: Sequence[str],
        relations: Sequence[str],
        d_cat: int,
        d_rel: int,
        init_bias: float = 0.0,
        init_scale: float = 0.01,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        self.categories = list(categories)
        self.relations = list(relations)
        self.cat_index = {c: i for i, c in enumerate(self.categories)}
        self.rel_index = {r: i for i, r in enumerate(self.relations)}
        # Drawn feature-major, so that features appended to the layout leave the draws of the others unchanged.
        self.cat_weight = nn.Parameter(torch.randn(d_cat, len(self.categories), generator=generator).T.contiguous()
                                       * init_scale)  # fmt: skip
        self.cat_bias = nn.Parameter(torch.full((len(self.categories),), init_bias))
        self.rel_weight = nn.Parameter(torch.randn(d_rel, len(self.relations), generator=generator).T.contiguous()
                                       * init_scale)  # fmt: skip
        self.rel_bias = nn.Parameter(torch.full((len(self.relations),), init_bias))

    def forward(self, cat: torch.Tensor, rel: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        cat_scores = self.cat_weight @ cat.T + self.cat_bias[:, None]
        rel_scores = torch.einsum("rd,abd->rab", self.rel_weight, rel) + self.rel_bias[:, None, None]
        return cat_scores, rel_scores

    def weights(self) -> list[torch.Tensor]:
        """The parameters the L2 penalty applies to (not the biases)."""
        return [self.cat_weight, self.rel_weight]


class ParseScorer(nn.Module):
    """``f_prs = θ_prs · φ_prs``: a weight per parse feature; features outside the vocabulary weigh nothing."""

    def __init__(self, features: Iterable[str], init: Mapping[str, float] | None = None) -> None:
        super().__init__()
        self.features = sorted(set(features) | set(init or {}))
        self.index = {f: i for i, f in enumerate(self.features)}
        w = torch.zeros(len(self.features))
        for name, value in (init or {}).items():
            w[self.index[name]] = float(value)
        self.weight = nn.Parameter(w)

    def forward(self, counts: Sequence[tuple[tuple[str, int], ...]]) -> torch.Tensor:
        """Scores ``[P]`` of parses given their feature counts."""
        rows, cols, vals = [], [], []
        for p, feats in enumerate(counts):
            for name, n in feats:
                j = self.index.get(name)
                if j is not None:
                    rows.append(p)
                    cols.append(j)
                    vals.append(float(n))
        if not rows:
            return torch.zeros(len(counts))
        m = torch.zeros(len(counts), len(self.features))
        m[rows, cols] = torch.tensor(vals)
        return m @ self.weight

    def weight_map(self) -> dict[str, float]:
        """The weights as a plain mapping, for the chart parser."""
        return dict(zip(self.features, self.weight.detach().tolist(), strict=True))
