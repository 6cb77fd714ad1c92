"""Cross-validation folds, deterministic for a seed.

``scene`` folds hold out whole scene groups (GRE3D3's mirror-image scenes share a group), so a model cannot
pass by remembering where each scene's target is. ``participant`` folds hold out people, as the seed paper did.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from lsp_torch.data.corpus import Corpus
from lsp_torch.errors import ConfigError

__all__ = ["Fold", "make_folds", "SPLITS"]

SPLITS = ("scene", "participant")


@dataclass(frozen=True)
class Fold:
    index: int
    train: tuple[int, ...]  # indices into corpus.examples
    test: tuple[int, ...]
    held_out: tuple[str, ...]  # the groups or participants held out


def make_folds(corpus: Corpus, split: str = "scene", k: int = 5, seed: int = 0) -> list[Fold]:
    """Split the examples into ``k`` folds by held-out scene groups or participants."""
    if split == "scene":
        keys = [corpus.scenes[e.scene_id].group for e in corpus.examples]
    elif split == "participant":
        keys = [e.participant for e in corpus.examples]
    else:
        raise ConfigError(f"split={split!r}: must be one of {', '.join(SPLITS)}")
    counts = Counter(keys)
    units = sorted(counts)
    if k < 2 or k > len(units):
        unit = "scene groups" if split == "scene" else "participants"
        raise ConfigError(f"folds={k}: {corpus.root} has {len(units)} {unit}, so folds must be 2 to {len(units)}")
    rng = np.random.default_rng(seed)
    order = [units[i] for i in rng.permutation(len(units))]
    # Greedy balancing by example count; ties broken by fold index so the result is deterministic.
    load = [0] * k
    assign: dict[str, int] = {}
    for unit in sorted(order, key=lambda u: -counts[u]):
        f = min(range(k), key=lambda i: (load[i], i))
        assign[unit] = f
        load[f] += counts[unit]
    folds = []
    for f in range(k):
        test = tuple(i for i, key in enumerate(keys) if assign[key] == f)
        train = tuple(i for i, key in enumerate(keys) if assign[key] != f)
        held = tuple(sorted((u for u in units if assign[u] == f), key=str))
        folds.append(Fold(index=f, train=train, test=test, held_out=held))
    return folds
