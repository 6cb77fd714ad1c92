"""Gold knowledge bases from the scene annotation and ``gold_lexicon.json`` (for judging, never training).

A predicate named after a word is true where that word's gold meaning holds. Category predicates take the
meaning of the first of their words found under ``type``, ``color``, ``size`` or ``location``; a relation
predicate ``w-rel`` takes the relation that has ``w`` as a one-word phrase ("on", "atop", "beside"), else the one
relation whose phrases contain ``w`` ("top" in "on top of", "front" in "in front of"); words shared by several
relations' phrases ("of", "to") have no gold meaning. Predicates without a gold meaning are false everywhere.
The derived relations and locations follow the lexicon's ``derived`` rules (a scene marked
``relations_complete``, such as a synthetic 3D one, lists every relation instead); "middle" (not defined there) is
the object that is neither the left-most nor the right-most.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import torch

from lsp_torch.data.corpus import Scene
from lsp_torch.semantics.graph import BoolKB

__all__ = ["GoldLexicon", "gold_kb", "gold_relation", "gold_category"]

CATEGORY_ATTRIBUTES = ("type", "color", "size", "location")


@dataclass
class GoldLexicon:
    """Word meanings: ``word -> (attribute, value)`` for categories and ``word -> relation`` for relations."""

    categories: dict[str, tuple[str, str]]
    relation_phrases: dict[str, list[str]]  # relation -> its phrases

    @classmethod
    def load(cls, path: str | Path) -> GoldLexicon:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        cats: dict[str, tuple[str, str]] = {}
        for attr in CATEGORY_ATTRIBUTES:
            for value, words in data.get(attr, {}).items():
                for w in words:
                    cats.setdefault(w.lower(), (attr, value))
        rels = {r: [p.lower() for p in phrases] for r, phrases in data.get("relation", {}).items()}
        return cls(cats, rels)

    def category(self, words: Iterable[str]) -> tuple[str, str] | None:
        for w in words:
            if w.lower() in self.categories:
                return self.categories[w.lower()]
        return None

    def relation(self, words: Iterable[str]) -> str | None:
        words = [w.lower() for w in words]
        for w in words:
            for rel, phrases in self.relation_phrases.items():
                if w in phrases:
                    return rel
        for w in words:
            holders = {rel for rel, phrases in self.relation_phrases.items() if any(w in p.split() for p in phrases)}
            if len(holders) == 1:
                return holders.pop()
        return None


def _centre_x(scene: Scene) -> list[float]:
    return [o.bbox[0] + o.bbox[2] / 2 for o in scene.objects]


def gold_relation(scene: Scene, relation: str) -> torch.Tensor:
    """bool ``[E, E]``: ``[t, l]`` when relation(t, l) holds among the annotated objects."""
    ids = [o.id for o in scene.objects]
    n = len(ids)
    m = torch.zeros(n, n, dtype=torch.bool)
    listed = {(a, r, b) for a, r, b in scene.relations}
    if scene.extra.get("relations_complete"):  # a 3D scene lists every relation that holds
        for i, a in enumerate(ids):
            for j, b in enumerate(ids):
                m[i, j] = (a, relation, b) in listed or (relation == "below" and (b, "on-top-of", a) in listed)
        return m
    cx = _centre_x(scene)
    for i, a in enumerate(ids):
        for j, b in enumerate(ids):
            if i == j:
                continue
            m[i, j] = {
                "on-top-of": (a, "on-top-of", b) in listed,
                "in-front-of": (a, "in-front-of", b) in listed,
                "next-to": (a, "next-to", b) in listed or (b, "next-to", a) in listed,
                "left-of": cx[i] < cx[j],
                "right-of": cx[i] > cx[j],
                "behind": (b, "in-front-of", a) in listed,
                "below": (b, "on-top-of", a) in listed,
            }.get(relation, False)
    return m


def gold_category(scene: Scene, attribute: str, value: str) -> torch.Tensor:
    """bool ``[E]``: where the attribute has that value (locations derived from boxes and relations)."""
    objs = scene.objects
    n = len(objs)
    if attribute in ("type", "color", "size"):
        return torch.tensor([getattr(o, attribute) == value for o in objs], dtype=torch.bool)
    if attribute != "location":
        return torch.zeros(n, dtype=torch.bool)
    cx = _centre_x(scene)
    out = torch.zeros(n, dtype=torch.bool)
    if value in ("left", "right"):
        pick = min if value == "left" else max
        for i, o in enumerate(objs):
            same = [j for j, p in enumerate(objs) if p.type == o.type]
            pool = same if len(same) >= 2 else list(range(n))
            out[i] = pick(pool, key=lambda j: cx[j]) == i
    elif value == "top":
        out = gold_relation(scene, "on-top-of").any(dim=1)
    elif value == "front":
        out = gold_relation(scene, "in-front-of").any(dim=1)
    elif value == "middle" and n >= 3:
        lo, hi = min(range(n), key=lambda j: cx[j]), max(range(n), key=lambda j: cx[j])
        out = torch.tensor([i not in (lo, hi) for i in range(n)], dtype=torch.bool)
    return out


def gold_kb(
    scene: Scene,
    gold: GoldLexicon,
    categories: dict[str, Iterable[str]],
    relations: dict[str, Iterable[str]],
) -> BoolKB:
    """The gold knowledge base of a scene for predicates given with the words that name them."""
    kb = BoolKB(len(scene.objects))
    for pred, words in categories.items():
        meaning = gold.category(words)
        if meaning is not None:
            kb.categories[pred] = gold_category(scene, *meaning)
    for pred, words in relations.items():
        rel = gold.relation(words)
        if rel is not None:
            kb.relations[pred] = gold_relation(scene, rel)
    return kb
