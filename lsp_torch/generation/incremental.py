"""Dale and Reiter's Incremental Algorithm (1995) with a relational extension, on symbolic attributes.

The classic REG baseline: walk a preference order of attributes, keep a property of the target when it rules
out some remaining distractor, stop when none remain; the head noun (``type``) is always included. The
relational extension, in the manner of Dale and Haddock (1991): when distractors remain (or always, in
``relational`` mode, as Table III's descriptions are noun-relation-noun), add the first relation in a preference
order that holds between the target and some other object, and describe that landmark the same way. It runs
on the annotation (an oracle-perception baseline no learning system gets).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from lsp_torch.data.corpus import Scene
from lsp_torch.data.gold import gold_relation

__all__ = ["incremental_algorithm", "relational_incremental", "IADescription", "describe_annotated",
           "RELATION_ORDER", "RELATION_WORDS"]  # fmt: skip

PREFERENCE = ("type", "color", "size")
RELATION_ORDER = ("on-top-of", "in-front-of", "next-to", "below", "behind", "left-of", "right-of")
RELATION_WORDS = {"on-top-of": "on top of", "in-front-of": "in front of", "next-to": "next to", "below": "below",
                  "behind": "behind", "left-of": "to the left of", "right-of": "to the right of"}  # fmt: skip


def incremental_algorithm(
    objects: Sequence[Mapping[str, str]],
    target: int,
    preference: Sequence[str] = PREFERENCE,
    distractors: Sequence[int] | None = None,
) -> tuple[dict[str, str], set[int]]:
    """The attributes chosen for ``objects[target]`` and the distractors left (empty when it succeeded)."""
    left = set(range(len(objects))) - {target} if distractors is None else set(distractors) - {target}
    chosen: dict[str, str] = {}
    for attr in preference:
        value = objects[target][attr]
        ruled_out = {d for d in left if objects[d].get(attr) != value}
        if ruled_out:
            chosen[attr] = value
            left -= ruled_out
        if not left:
            break
    if "type" in objects[target] and "type" not in chosen:
        chosen["type"] = objects[target]["type"]
    return chosen, left


@dataclass
class IADescription:
    attributes: dict[str, str]
    relation: str | None = None
    landmark: int | None = None
    landmark_attributes: dict[str, str] | None = None

    @property
    def text(self) -> str:
        def np_(attrs: dict[str, str]) -> str:
            return " ".join(["the", *[attrs[a] for a in ("size", "color") if a in attrs], attrs.get("type", "one")])

        out = np_(self.attributes)
        if self.relation is not None and self.landmark_attributes is not None:
            out += f" {RELATION_WORDS[self.relation]} {np_(self.landmark_attributes)}"
        return out


def relational_incremental(
    objects: Sequence[Mapping[str, str]],
    relations: Mapping[str, np.ndarray],
    target: int,
    always_relate: bool = True,
    preference: Sequence[str] = PREFERENCE,
) -> IADescription:
    """IA, then (when distractors remain, or always) the first holding relation and its landmark's IA."""
    attrs, left = incremental_algorithm(objects, target, preference)
    if not left and not always_relate:
        return IADescription(attrs)
    for rel in RELATION_ORDER:
        m = relations.get(rel)
        if m is None:
            continue
        landmarks = [j for j in range(len(objects)) if j != target and m[target, j]]
        if not landmarks:
            continue
        # the landmark that keeps fewest distractors in the relation to it, then the lowest index
        lm = min(landmarks, key=lambda j, m=m: (sum(bool(m[d, j]) for d in left), j))
        lm_attrs, _ = incremental_algorithm(objects, lm, preference)
        return IADescription(attrs, rel, lm, lm_attrs)
    return IADescription(attrs)


def describe_annotated(scene: Scene, target: str, always_relate: bool = True) -> IADescription:
    """The relational IA on a scene's annotation (types, colours, sizes, and the derived relations)."""
    objects = [{"type": o.type, "color": o.color, "size": o.size} for o in scene.objects]
    relations = {r: gold_relation(scene, r).numpy() for r in RELATION_ORDER}
    return relational_incremental(objects, relations, scene.object_index(target), always_relate)
