"""Baselines of Tables I and II: random, a scene-memorising baseline, and the per-noun-phrase SVM.

- ``random``: a segment drawn uniformly; reported as its expected accuracy (1/E per example).
- ``memorise``: for a test scene, the segment most often pointed at in that scene during training (random for
  scenes never seen in training). Under ``split=participant`` on GRE3D3 it scores 1.0: that is why the default
  split holds out scene groups.
- ``no_language``: a classifier that never reads a word. Each segment is described by its category features and
  the max and min of its relation features to the other segments of its scene (where it stands among them);
  a logistic regression with balanced classes, trained on the training scenes' pointed-at segments against
  the others, picks the most likely segment of each test scene for every description of it. It measures how
  much of a figure a scene prior explains ("the target is the small object on top").
- ``svm``: one linear SVM per noun-phrase string ("green book", "book"; determiners dropped) on the same
  normalised category features, positives the pointed-at segments and negatives the other segments of the
  training scenes; a test phrase without an SVM falls back to random (Table II).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
from sklearn.linear_model import LogisticRegression
from sklearn.preprocessing import StandardScaler
from sklearn.svm import LinearSVC

from lsp_torch.learning.data import Instance
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.perception.features import SceneFeatures

__all__ = ["random_accuracy", "memorise_accuracy", "PhraseSVM", "SceneClassifier"]


def _weighted(correct: Sequence[float], instances: Sequence[Instance]) -> float:
    total = sum(i.weight for i in instances)
    return sum(c * i.weight for c, i in zip(correct, instances, strict=True)) / max(total, 1)


def random_accuracy(instances: Sequence[Instance], features: dict[str, SceneFeatures]) -> float:
    return _weighted([(1.0 / features[i.scene_id].num_segments) if i.target is not None else 0.0
                      for i in instances], instances)  # fmt: skip


def memorise_accuracy(train: Sequence[Instance], test: Sequence[Instance], features: dict[str, SceneFeatures]) -> float:
    seen: dict[str, Counter] = {}
    for inst in train:
        if inst.gold is not None:
            seen.setdefault(inst.scene_id, Counter())[int(np.flatnonzero(inst.gold)[0])] += inst.weight
    scores = []
    for inst in test:
        if inst.target is None:
            scores.append(0.0)
        elif inst.scene_id in seen:
            scores.append(float(seen[inst.scene_id].most_common(1)[0][0] == inst.target))
        else:
            scores.append(1.0 / features[inst.scene_id].num_segments)
    return _weighted(scores, test)


def phrase_key(inst: Instance) -> str:
    return " ".join(t.lemma for t in inst.tokens if t.pos != "DET")


class PhraseSVM:
    """Independent linear SVMs, one per noun-phrase string."""

    def __init__(self, normalizer: FeatureNormalizer, c: float = 1.0, seed: int = 0) -> None:
        self.normalizer = normalizer
        self.c = c
        self.seed = seed
        self.models: dict[str, LinearSVC | int] = {}

    def fit(self, train: Sequence[Instance], features: dict[str, SceneFeatures]) -> PhraseSVM:
        data: dict[str, tuple[list[np.ndarray], list[int]]] = {}
        for inst in train:
            if inst.gold is None:
                continue
            cat, _ = self.normalizer(features[inst.scene_id])
            xs, ys = data.setdefault(phrase_key(inst), ([], []))
            for e in range(cat.shape[0]):
                for _ in range(inst.weight):
                    xs.append(cat[e].numpy())
                    ys.append(int(inst.gold[e]))
        for key, (xs, ys) in data.items():
            if len(set(ys)) < 2:
                self.models[key] = ys[0]
                continue
            self.models[key] = LinearSVC(C=self.c, random_state=self.seed).fit(np.stack(xs), np.array(ys))
        return self

    def accuracy(self, test: Sequence[Instance], features: dict[str, SceneFeatures]) -> float:
        scores = []
        for inst in test:
            model = self.models.get(phrase_key(inst))
            E = features[inst.scene_id].num_segments
            if inst.target is None:
                scores.append(0.0)
            elif model is None or isinstance(model, int):
                scores.append(1.0 / E)
            else:
                cat, _ = self.normalizer(features[inst.scene_id])
                scores.append(float(int(np.argmax(model.decision_function(cat.numpy()))) == inst.target))
        return _weighted(scores, test)


class SceneClassifier:
    """The ``no_language`` baseline: which segment of a scene people point at, from the scene alone."""

    def __init__(self, normalizer: FeatureNormalizer, c: float = 1.0, seed: int = 0) -> None:
        self.normalizer = normalizer
        self.scaler = StandardScaler()
        self.model = LogisticRegression(C=c, class_weight="balanced", max_iter=2000, random_state=seed)

    def segment_features(self, f: SceneFeatures) -> np.ndarray:
        """``[E, D_cat + 2 D_rel]``: each segment's own features and the max and min of its relations."""
        cat, rel = self.normalizer(f)
        cat, rel = cat.numpy().astype(np.float64), rel.numpy().astype(np.float64)
        n = cat.shape[0]
        if n < 2:
            return np.concatenate([cat, np.zeros((n, 2 * rel.shape[2]))], axis=1)
        others = ~np.eye(n, dtype=bool)
        hi = np.stack([rel[e][others[e]].max(axis=0) for e in range(n)])
        lo = np.stack([rel[e][others[e]].min(axis=0) for e in range(n)])
        return np.concatenate([cat, hi, lo], axis=1)

    def fit(self, train: Sequence[Instance], features: dict[str, SceneFeatures]) -> SceneClassifier:
        xs, ys, ws = [], [], []
        for inst in train:
            if inst.gold is None:
                continue
            x = self.segment_features(features[inst.scene_id])
            xs.append(x)
            ys.append(inst.gold.astype(int))
            ws.append(np.full(len(x), float(inst.weight)))
        x, y, w = np.concatenate(xs), np.concatenate(ys), np.concatenate(ws)
        if len(set(y.tolist())) < 2:  # every pointed-at segment alone in its scene: nothing to tell apart
            self.model = None  # type: ignore[assignment]
            return self
        self.model.fit(self.scaler.fit_transform(x), y, sample_weight=w)
        return self

    def choose(self, f: SceneFeatures) -> int:
        """The segment this baseline answers for any description of the scene."""
        if self.model is None:
            return 0
        return int(np.argmax(self.model.decision_function(self.scaler.transform(self.segment_features(f)))))

    def accuracy(self, test: Sequence[Instance], features: dict[str, SceneFeatures]) -> float:
        picks = {sid: self.choose(features[sid]) for sid in {i.scene_id for i in test}}
        return _weighted([float(i.target is not None and picks[i.scene_id] == i.target) for i in test], test)
