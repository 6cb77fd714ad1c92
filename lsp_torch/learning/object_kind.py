"""Every object is of some kind: on each segment of a training scene, some object noun is true.

The structured hinge teaches a noun only where the gold and the loss-augmented explanations disagree, and "the
cube" of a landmark is met as well by the one cube the explanation picks as by all of them: so a landmark noun
drifts to zero on the objects nobody pointed at. In GRE3D3 "cube" scores a large cube beneath a ball +0.01 (and
-0.09 on another), and the presupposition of "the cube to the left of the ball" is then met most cheaply by
calling the left cube no cube. Children take every object to have a name even before they know it (the
"naming insight"); this is that assumption as a prior over the objects of the training scenes, the pointed-at
and the unnamed ones: the hinge ``max(0, margin - max_n s_n(e))`` over the object nouns ``n``
(``exclusivity.object_nouns``, from the training utterances alone) pushes the noun the classifiers trust most on
each segment up, and only that one, so "ball" and "cube" still compete through the exclusivity prior.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

import torch

__all__ = ["ObjectKindSettings", "ObjectKindPrior"]


@dataclass(frozen=True)
class ObjectKindSettings:
    """``conf/trainer`` ``object_kind`` (the defaults are conf's, held equal by a test)."""

    weight: float = 0.0  # 0: off (the paper's learner)
    margin: float = 1.0


class ObjectKindPrior:
    """The hinge on one scene's category scores ``[C, E]``: mean over segments, times the weight."""

    def __init__(self, nouns: Collection[str], index: Mapping[str, int], settings: ObjectKindSettings) -> None:
        self.nouns = sorted(n for n in nouns if n in index)
        self.settings = settings
        self._rows = torch.tensor([index[n] for n in self.nouns], dtype=torch.long)

    def __call__(self, cat_scores: torch.Tensor) -> torch.Tensor:
        if not self.nouns or self.settings.weight == 0 or cat_scores.shape[1] == 0:
            return torch.zeros(())
        best = cat_scores[self._rows].max(dim=0).values  # [E]
        return self.settings.weight * torch.clamp(self.settings.margin - best, min=0.0).mean()
