"""The word-meaning priors (issue 16) of one set of training utterances, as the trainer and the online learner add
them to the structured hinge: mutual exclusivity of words and of relations, the object kind prior, and the shape
bias's mask. Both learners build them here, from the utterances they learn from, so a model taught online keeps
the constraints it was trained under."""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import torch

from lsp_torch.learning.data import Instance
from lsp_torch.learning.exclusivity import (
    ExclusivityPrior,
    ExclusivitySettings,
    RelationExclusivityPrior,
    exclusive_pairs,
    exclusive_relation_pairs,
    object_modifiers,
    object_nouns,
)
from lsp_torch.learning.model import LSPModel
from lsp_torch.learning.object_kind import ObjectKindPrior, ObjectKindSettings
from lsp_torch.learning.shape_bias import ShapeBiasSettings, hold_at_zero, noun_feature_mask

__all__ = ["PriorSettings", "Priors", "build_priors"]

log = logging.getLogger(__name__)

ScorePrior = Callable[[torch.Tensor], torch.Tensor]


class PriorSettings(Protocol):
    """What a learner's settings say about the priors (``TrainerSettings``, ``OnlineSettings``)."""

    exclusivity: ExclusivitySettings
    shape_bias: ShapeBiasSettings
    object_kind: ObjectKindSettings


@dataclass(frozen=True)
class Priors:
    """The priors that are on (None where off)."""

    words: ExclusivityPrior | None = None
    relations: RelationExclusivityPrior | None = None
    kinds: ObjectKindPrior | None = None
    held: torch.Tensor | None = None  # the shape bias: noun weights held at zero

    def on_categories(self, warm: bool = True) -> ScorePrior | None:
        """The sum of the priors on a scene's category scores; the exclusivity prior only once ``warm``."""
        on = [p for p in (self.words if warm else None, self.kinds) if p is not None]
        if len(on) <= 1:
            return on[0] if on else None
        return lambda cat: torch.stack([p(cat) for p in on]).sum()

    def on_relations(self, warm: bool = True) -> ScorePrior | None:
        """The prior on a scene's relation scores (after the exclusivity warm-up)."""
        return self.relations if warm else None

    def project(self, model: LSPModel) -> None:
        """Put the held weights back at zero (after each step)."""
        if self.held is not None:
            hold_at_zero(model.grounding, self.held)


def build_priors(instances: Sequence[Instance], model: LSPModel, blocks: Mapping[str, slice],
                 settings: PriorSettings, description: str | None = None) -> Priors:  # fmt: skip
    """The priors ``settings`` switch on, from ``instances``' utterances; ``blocks`` are the category feature
    blocks of the scenes; ``description`` names the set in the log (None: not logged)."""
    ex = settings.exclusivity
    say = log.info if description is not None else log.debug
    words = relations = kinds = held = None
    if ex.weight > 0:
        pairs = exclusive_pairs(instances, model.lexicon, ex)
        say("%s: %d exclusive word pairs: %s", description, len(pairs), ", ".join(f"{a}/{b}" for a, b in pairs))
        words = ExclusivityPrior(pairs, model.grounding.cat_index, ex)
    if ex.relations > 0:
        pairs = exclusive_relation_pairs(instances, model.lexicon, ex)
        say("%s: %d exclusive relation pairs: %s", description, len(pairs), ", ".join(f"{a}/{b}" for a, b in pairs))
        relations = RelationExclusivityPrior(pairs, model.grounding.rel_index, ex)
    bias = settings.shape_bias
    uses_nouns = bool(bias.ignore) or settings.object_kind.weight > 0
    nouns = object_nouns(instances, model.lexicon, ex) if uses_nouns and instances else set()
    adjectives = object_modifiers(instances, model.lexicon, ex) if bias.adjectives and instances else set()
    if (bias.ignore or bias.adjectives) and instances:
        held = noun_feature_mask(model.grounding, nouns, blocks, bias, adjectives)
        say("%s: shape bias on %s (%d weights held at zero)", description, ", ".join(sorted(nouns | adjectives)),
            int(held.sum()))
        hold_at_zero(model.grounding, held)
    if settings.object_kind.weight > 0:
        kinds = ObjectKindPrior(nouns, model.grounding.cat_index, settings.object_kind)
        say("%s: every segment is one of %s", description, ", ".join(kinds.nouns))
    return Priors(words, relations, kinds, held)
