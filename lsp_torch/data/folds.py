"""Cross-validation folds, deterministic for a seed.

``scene`` folds hold out whole scene groups (GRE3D3's mirror-image scenes share a group), so a model cannot
pass by remembering where each scene's target is. ``participant`` folds hold out people, as the seed paper did.
Development folds (``dev_folds``) lie inside each fold's training part: a setting chosen on them never saw the
examples that fold reports. By default each fold holds out the first of its ``dev_folds`` inner splits;
``dev_splits`` up to ``dev_folds`` holds out each of the first ``dev_splits`` in turn (``dev_splits=dev_folds``: a
full inner cross-validation, every training unit held out once a fold), so a choice rests on several times the
held-out examples. The inner split ``j`` of fold ``f`` is fold index ``j * k + f``: the first ``k`` are the
default's, whatever ``dev_splits`` says.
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


def _assign(counts: Counter, k: int, seed: int) -> dict:
    """Each unit (scene group or participant) to one of ``k`` folds, balanced by example count."""
    units = sorted(counts)
    rng = np.random.default_rng(seed)
    order = [units[i] for i in rng.permutation(len(units))]
    # Greedy balancing by example count; ties broken by fold index so the result is deterministic.
    load = [0] * k
    assign: dict = {}
    for unit in sorted(order, key=lambda u: -counts[u]):
        f = min(range(k), key=lambda i: (load[i], i))
        assign[unit] = f
        load[f] += counts[unit]
    return assign


def make_folds(
    corpus: Corpus, split: str = "scene", k: int = 5, seed: int = 0, dev_folds: int = 0, dev_splits: int = 1
) -> list[Fold]:
    """Split the examples into ``k`` folds by held-out scene groups or participants. With ``dev_folds`` >= 2
    each fold becomes its development folds: the training part's units split ``dev_folds`` ways, the first
    ``dev_splits`` of them each held out (``test``) in turn and the rest trained on, so the fold's own test
    examples are in neither."""
    if split == "scene":
        keys = [corpus.scenes[e.scene_id].group for e in corpus.examples]
    elif split == "participant":
        keys = [e.participant for e in corpus.examples]
    else:
        raise ConfigError(f"split={split!r}: must be one of {', '.join(SPLITS)}")
    counts = Counter(keys)
    units = sorted(counts)
    unit_name = "scene groups" if split == "scene" else "participants"
    if k < 2 or k > len(units):
        raise ConfigError(f"folds={k}: {corpus.root} has {len(units)} {unit_name}, so folds must be 2 to {len(units)}")
    assign = _assign(counts, k, seed)
    folds = []
    for f in range(k):
        test = tuple(i for i, key in enumerate(keys) if assign[key] == f)
        train = tuple(i for i, key in enumerate(keys) if assign[key] != f)
        held = tuple(sorted((u for u in units if assign[u] == f), key=str))
        folds.append(Fold(index=f, train=train, test=test, held_out=held))
    if not dev_folds:
        if dev_splits != 1:
            raise ConfigError(f"dev_splits={dev_splits}: only development folds have inner splits (set dev_folds)")
        return folds
    inner = len(units) - max(len(f.held_out) for f in folds)
    if dev_folds < 2 or dev_folds > inner:
        raise ConfigError(f"dev_folds={dev_folds}: a fold of {corpus.root} trains on {inner} {unit_name}, so "
                          f"dev_folds must be 2 to {inner} (0: no development folds)")  # fmt: skip
    if not 1 <= dev_splits <= dev_folds:
        raise ConfigError(f"dev_splits={dev_splits}: must be 1 to dev_folds={dev_folds} "
                          "(the inner splits held out in turn)")
    return [_development(f, keys, dev_folds, seed, j, j * k + f.index) for j in range(dev_splits) for f in folds]


def _development(fold: Fold, keys: list, k: int, seed: int, split: int, index: int) -> Fold:
    """The development fold inside ``fold``'s training part that holds out its inner ``split`` (the inner
    splits are seeded by the fold, so folds differ)."""
    assign = _assign(Counter(keys[i] for i in fold.train), k, seed * 1000 + fold.index)
    test = tuple(i for i in fold.train if assign[keys[i]] == split)
    train = tuple(i for i in fold.train if assign[keys[i]] != split)
    held = tuple(sorted((u for u, f in assign.items() if f == split), key=str))
    return Fold(index=index, train=train, test=test, held_out=held)
