"""The all-objects evaluation: does a model find every object of a held-out scene from a description of it?

People describe the object they were shown, and in GRE3D3 that is always the small object on or in front of
another, so Table I cannot tell reading the words from knowing where targets stand. Here every annotated object
of a held-out scene that has a segment gets one templated description that is true of it alone by the
annotation: the shortest of type, colour + type, size + type, size + colour + type that holds of that object
only; else the shortest such phrase with a relation of the annotation to a landmark that has a unique phrase of
its own ("the red cube next to the small green ball"); else it is skipped (and counted). The words are the forms
the corpus's people use most for each value and relation (``gold_lexicon.json`` maps forms to values: this is
the evaluation side); a value or relation its people name fewer than ``min_uses`` times has no word, so no
template asks for a word the corpus never teaches (GRE3D3's people never say "behind" or "below": the cube under
a ball has no description there). Each description is grounded as a held-out description is, and scored against the
object's segment.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lsp_torch.data.corpus import Corpus, Scene
from lsp_torch.data.gold import gold_relation

__all__ = ["SurfaceForms", "Templated", "describe_all", "score_rows", "target_of"]

ATTRIBUTES = ("type", "color", "size")
#: The attribute sets tried in order, shortest first.
PHRASES = (("type",), ("color", "type"), ("size", "type"), ("size", "color", "type"))
_WORD = re.compile(r"[^\W\d_]+(?:-[^\W\d_]+)*")


@dataclass(frozen=True)
class SurfaceForms:
    """The form people use most for each attribute value and relation of a corpus, for those they use at all."""

    values: dict[tuple[str, str], str]  # (attribute, value) -> word
    relations: dict[str, str]  # relation -> phrase
    uses: dict[tuple[str, str], int] = field(default_factory=dict)  # (attribute or "relation", value) -> uses

    @classmethod
    def from_corpus(cls, corpus: Corpus, gold_lexicon: str | Path, min_uses: int = 1) -> SurfaceForms:
        """``min_uses``: how often the corpus's descriptions must name a value or relation (any of its forms)
        for templates to use it; 0 keeps every one the lexicon lists."""
        data = json.loads(Path(gold_lexicon).read_text(encoding="utf-8"))
        forms: dict[tuple[str, ...], tuple[str, str]] = {}  # token sequence -> (kind, key)
        for attr in ATTRIBUTES:
            for value, words in data.get(attr, {}).items():
                for w in words:
                    forms.setdefault(tuple(w.lower().split()), (attr, value))
        for rel, phrases in data.get("relation", {}).items():
            for p in phrases:
                forms.setdefault(tuple(p.lower().split()), ("relation", rel))
        longest = max((len(f) for f in forms), default=1)
        counts: dict[tuple[str, str], Counter] = {}
        for ex in corpus.examples:
            toks = _WORD.findall(ex.text.lower())
            i = 0
            while i < len(toks):
                for n in range(min(longest, len(toks) - i), 0, -1):  # longest match first
                    got = forms.get(tuple(toks[i : i + n]))
                    if got is not None:
                        counts.setdefault(got, Counter())[" ".join(toks[i : i + n])] += 1
                        i += n
                        break
                else:
                    i += 1

        def best(key: tuple[str, str], candidates: Iterable[str]) -> str:
            seen = counts.get(key, Counter())
            ranked = sorted(candidates, key=lambda w: (-seen[w.lower()], w))
            return ranked[0].lower()

        uses = {key: sum(c.values()) for key, c in counts.items()}

        def named(key: tuple[str, str]) -> bool:
            return uses.get(key, 0) >= min_uses

        values = {(a, v): best((a, v), ws) for a in ATTRIBUTES for v, ws in data.get(a, {}).items() if named((a, v))}
        relations = {r: best(("relation", r), ps) for r, ps in data.get("relation", {}).items()
                     if named(("relation", r))}  # fmt: skip
        return cls(values, relations, uses)

    def phrase(self, obj: Any, attrs: Sequence[str]) -> str | None:
        """The noun phrase for these attributes of an annotated object (None when a value has no word)."""
        words = []
        for a in attrs:
            w = self.values.get((a, getattr(obj, a)))
            if w is None:
                return None
            words.append(w)
        return " ".join(words)


@dataclass(frozen=True)
class Templated:
    """One object's templated description."""

    scene_id: str
    object_id: str
    text: str
    relational: bool
    landmark: str | None = None


@dataclass
class Described:
    """What ``describe_all`` found for a set of scenes."""

    rows: list[Templated] = field(default_factory=list)
    skipped: list[tuple[str, str, str]] = field(default_factory=list)  # scene, object, why


def _matches(scene: Scene, attrs: Sequence[str], obj: Any) -> np.ndarray:
    return np.array([all(getattr(o, a) == getattr(obj, a) for a in attrs) for o in scene.objects])


def describe(scene: Scene, index: int, surface: SurfaceForms) -> Templated | str:
    """A unique templated description of ``scene.objects[index]``, or why there is none."""
    obj = scene.objects[index]
    for attrs in PHRASES:
        words = surface.phrase(obj, attrs)
        if words is not None and _matches(scene, attrs, obj).sum() == 1:
            return Templated(scene.id, obj.id, f"the {words}", False)
    unique_landmarks = []
    for j, other in enumerate(scene.objects):
        if j == index:
            continue
        for attrs in PHRASES:
            words = surface.phrase(other, attrs)
            if words is not None and _matches(scene, attrs, other).sum() == 1:
                unique_landmarks.append((j, words))
                break
    for attrs in PHRASES:
        words = surface.phrase(obj, attrs)
        if words is None:
            continue
        same = _matches(scene, attrs, obj)
        for rel, rel_words in surface.relations.items():
            holds = gold_relation(scene, rel).numpy()
            for j, lm_words in unique_landmarks:
                if holds[index, j] and (same & holds[:, j]).sum() == 1:
                    text = f"the {words} {rel_words} the {lm_words}"
                    return Templated(scene.id, obj.id, text, True, scene.objects[j].id)
    return "no unique phrase, and no relation to a uniquely named landmark singles it out"


def describe_all(corpus: Corpus, scene_ids: Iterable[str], surface: SurfaceForms,
                 has_segment: Callable[[str, str], bool]) -> Described:  # fmt: skip
    """Templated descriptions of every annotated object with a segment in these scenes."""
    out = Described()
    for sid in sorted(scene_ids, key=str):
        scene = corpus.scenes[sid]
        for i, obj in enumerate(scene.objects):
            if not has_segment(sid, obj.id):
                out.skipped.append((sid, obj.id, "no segment"))
                continue
            got = describe(scene, i, surface)
            if isinstance(got, str):
                out.skipped.append((sid, obj.id, got))
            else:
                out.rows.append(got)
    return out


def target_of(corpus: Corpus) -> dict[str, str]:
    """Each scene's target: the object its descriptions name most often (a corpus may have one per row)."""
    counts: dict[str, Counter] = {}
    for ex in corpus.examples:
        counts.setdefault(ex.scene_id, Counter())[ex.target] += 1
    return {sid: c.most_common(1)[0][0] for sid, c in counts.items()}


def score_rows(rows: Sequence[Templated], correct: Sequence[float], picked_target: Sequence[float],
               is_target: Sequence[bool], folds: Sequence[int], skipped: int) -> dict[str, Any]:  # fmt: skip
    """Accuracy overall, on targets, non-targets and relational rows, per fold; and ``ignores_language``, the
    share of non-target rows answered with the scene's target (``correct`` and ``picked_target`` may be
    expected values, for a random pick)."""

    def mean(mask: Iterable[bool]) -> float | None:
        vals = [c for c, m in zip(correct, mask, strict=True) if m]
        return float(np.mean(vals)) if vals else None

    n = len(rows)
    non_target = [not t for t in is_target]
    nt = [p for p, m in zip(picked_target, non_target, strict=True) if m]
    return {
        "overall": mean([True] * n),
        "target": mean(is_target),
        "non_target": mean(non_target),
        "relational": mean([r.relational for r in rows]),
        "per_fold": [mean([f == k for f in folds]) for k in sorted(set(folds))],
        "n": n,
        "n_relational": sum(r.relational for r in rows),
        "skipped": skipped,
        "ignores_language": float(np.mean(nt)) if nt else None,
    }
