"""Probes: each learned predicate whose word has a gold meaning, scored as a classifier of that attribute or
relation on the held-out scenes' segments (accuracy of ``score > 0`` and AUC). Accuracy on referents can hide
loose word meanings, a colour predicate firing on twice the objects it should; the probes show it."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import torch
from sklearn.metrics import roc_auc_score

from lsp_torch.data.corpus import Scene
from lsp_torch.data.gold import GoldLexicon, gold_category, gold_relation
from lsp_torch.learning.model import LSPModel
from lsp_torch.perception.scene import PerceivedScene

__all__ = ["ProbePool"]


class ProbePool:
    """Scores and gold labels pooled over folds (each fold's model on its own held-out scenes)."""

    def __init__(self) -> None:
        self.scores: dict[str, list[float]] = {}
        self.labels: dict[str, list[int]] = {}
        self.attribute: dict[str, str] = {}

    def add(self, model: LSPModel, gold: GoldLexicon, scenes: Iterable[tuple[Scene, PerceivedScene]]) -> None:
        cats, rels = model.lexicon.predicate_words()
        with torch.no_grad():
            for scene, perceived in scenes:
                if perceived.num_segments == 0:
                    continue
                cat, rel = model.scene_scores(perceived.features)
                matched = [(i, perceived.object_segment[o.id]) for i, o in enumerate(scene.objects)
                           if o.id in perceived.object_segment]  # fmt: skip
                for pred, idx in model.grounding.cat_index.items():
                    meaning = gold.category(cats.get(pred, {pred}))
                    if meaning is None:
                        continue
                    labels = gold_category(scene, *meaning)
                    self.attribute[pred] = f"{meaning[0]}={meaning[1]}"
                    for obj, seg in matched:
                        self.scores.setdefault(pred, []).append(float(cat[idx, seg]))
                        self.labels.setdefault(pred, []).append(int(labels[obj]))
                for pred, idx in model.grounding.rel_index.items():
                    relation = gold.relation(rels.get(pred, {pred.removesuffix("-rel")}))
                    if relation is None:
                        continue
                    labels = gold_relation(scene, relation)
                    self.attribute[pred] = relation
                    for oa, sa in matched:
                        for ob, sb in matched:
                            if oa != ob:
                                self.scores.setdefault(pred, []).append(float(rel[idx, sa, sb]))
                                self.labels.setdefault(pred, []).append(int(labels[oa, ob]))

    def report(self) -> dict[str, dict]:
        out = {}
        for pred in sorted(self.scores):
            s, y = np.array(self.scores[pred]), np.array(self.labels[pred])
            auc = float(roc_auc_score(y, s)) if 0 < y.sum() < len(y) else None
            out[pred] = {
                "accuracy": float(((s > 0) == (y == 1)).mean()),
                "auc": auc,
                "attribute": self.attribute[pred],
                "positives": int(y.sum()),
                "predicted_positive": int((s > 0).sum()),
                "n": int(len(y)),
            }
        return out
