"""Hand-made scenes for learning tests: feature tensors with known meaning and one pointed-at segment."""

from __future__ import annotations

import numpy as np
import torch

from lsp_torch.learning.data import Instance
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.tokens import tokenize


def toy_features(cat: np.ndarray, rel: np.ndarray, blocks: dict[str, slice]) -> SceneFeatures:
    """A scene of ``len(cat)`` segments in a row, with the given category and relation features."""
    boxes = torch.tensor([[20.0 * e, 0, 10, 10] for e in range(len(cat))])
    return SceneFeatures(torch.tensor(cat, dtype=torch.float32), torch.tensor(rel, dtype=torch.float32), boxes,
                         (100, 100), blocks)  # fmt: skip


def pointed(sid: str, text: str, target: int, n: int) -> Instance:
    """``text`` said of segment ``target`` of an ``n``-segment scene."""
    gold = np.zeros(n, dtype=bool)
    gold[target] = True
    return Instance(text, tokenize(text), sid, gold, target, 1, False, ())
