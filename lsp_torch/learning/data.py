"""Training and test instances: an utterance, a perceived scene and the denotation to learn or to predict.

The training denotation is the segment the pointing gesture indicates (the skeleton track, or the arrow tip
where there are no tracks), never the annotated target; evaluation compares predictions with the segment
matched to the annotated target. Identical
(utterance, scene, denotation) triples are merged into one instance with a weight.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lsp_torch.data.corpus import Corpus
from lsp_torch.perception.scene import PerceivedScene, Perceiver
from lsp_torch.semantics.tokens import Token, tokenize_many

__all__ = ["Instance", "make_instances"]


@dataclass
class Instance:
    text: str
    tokens: tuple[Token, ...]
    scene_id: str
    gold: np.ndarray | None  # bool [E]: the pointed-at segment (None when pointing found nothing)
    target: int | None  # the segment matched to the annotated target (None when it has no segment)
    weight: int
    relational: bool
    rows: tuple[int, ...]  # descriptions.csv rows merged into this instance


def make_instances(
    corpus: Corpus, indices: Sequence[int], perceived: dict[str, PerceivedScene] | Perceiver, merge: bool = True
) -> list[Instance]:
    """Instances for ``corpus.examples[i]`` for ``i`` in ``indices``."""
    examples = [corpus.examples[i] for i in indices]
    tokens = tokenize_many([e.text for e in examples])
    out: dict[tuple, Instance] = {}
    order: list[tuple] = []
    for n, (ex, toks) in enumerate(zip(examples, tokens, strict=True)):
        scene = corpus.scene_of(ex)
        p = perceived[ex.scene_id] if isinstance(perceived, dict) else perceived(scene)
        pointed = p.pointed_by(corpus.track(ex), ex.point)
        gold = None
        if pointed is not None:
            gold = np.zeros(p.num_segments, dtype=bool)
            gold[pointed] = True
        target = p.segment_of(ex.target)
        key = (tuple(t.text.lower() for t in toks), ex.scene_id, pointed, target) if merge else (n,)
        if key in out:
            inst = out[key]
            inst.weight += 1
            inst.rows = inst.rows + (ex.row,)
            continue
        out[key] = Instance(ex.text, toks, ex.scene_id, gold, target, 1, ex.relational, (ex.row,))
        order.append(key)
    return [out[k] for k in order]
