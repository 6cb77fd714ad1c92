"""Automatic judging of referring expressions against the scene annotation and ``gold_lexicon.json``.

Rules (the same for generated and human descriptions):

- Text is lower-cased and split into words (hyphenated words kept whole).
- The first relation phrase of the gold lexicon found left to right (longest phrase first at each position)
  splits the description into target words, relation and landmark words (up to the next relation phrase).
  A relation phrase counts only when a noun (a word with a gold ``type``) follows it: in "the ball on the left"
  "on" is not a relation.
- In each part, nouns are the words with a gold ``type``; adjectives the words with a gold ``color``, ``size``
  or ``location`` (locations read as the lexicon's ``derived`` rules say). A part with no noun counts one wrong
  noun ("the one on top of the cube"). Other words are ignored.
- The landmark is the object, other than the target, that makes the most of the landmark part true (the relation
  with all of the landmark words first, then the relation, then nouns, then adjectives): the judge reads the
  description charitably, as a listener would. The relation is correct only when it holds between the target
  and an object of which every landmark word is true ("the red cube on top of the ball" is wrong where the cube
  rests on a blue cube, even though it rests on something).
- No description (a model that found none) or a target without a segment is a ``miss``: wrong on every count.
- ``unique``: the objects that satisfy the target words, and the relation to some object satisfying the
  landmark words, are exactly the target.
- ``attributes`` are the description's attribute set in the corpus's ``pattern`` vocabulary (``tg_type``,
  ``tg_col``, ``tg_size``, ``tg_loc``, ``rel``, ``lm_type``, ...), for the Dice overlap with what people wrote.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import torch

from lsp_torch.data.corpus import Scene
from lsp_torch.data.gold import GoldLexicon, gold_category, gold_relation

__all__ = ["Judgement", "judge", "miss", "aggregate", "dice", "split_description"]

PATTERN_CODES = {"type": "type", "color": "col", "size": "size", "location": "loc"}


@dataclass
class Judgement:
    adjectives: int = 0
    adjectives_correct: int = 0
    nouns: int = 0
    nouns_correct: int = 0
    relational: bool = False
    relation_correct: bool = False
    unique: bool = False
    attributes: set[str] = field(default_factory=set)
    landmark: str | None = None

    @property
    def nouns_relation_correct(self) -> bool:
        return self.relational and self.relation_correct and self.nouns_correct == self.nouns


def miss() -> Judgement:
    """A description that is wrong on every count of Table III (none given, or no segment to describe)."""
    return Judgement(adjectives=1, nouns=1, relational=True)


def _words(text: str) -> list[str]:
    return re.findall(r"[a-z0-9]+(?:-[a-z0-9]+)*", text.lower())


def _relation_at(words: Sequence[str], i: int, phrases: list[tuple[tuple[str, ...], str]]) -> tuple[int, str] | None:
    for phrase, rel in phrases:
        if tuple(words[i : i + len(phrase)]) == phrase:
            return len(phrase), rel
    return None


def split_description(
    text: str, gold: GoldLexicon
) -> tuple[list[str], str | None, list[str]]:
    """(target words, relation or None, landmark words)."""
    words = _words(text)
    phrases = sorted(((tuple(p.split()), rel) for rel, ps in gold.relation_phrases.items() for p in ps),
                     key=lambda pr: -len(pr[0]))  # fmt: skip
    for i in range(len(words)):
        hit = _relation_at(words, i, phrases)
        if hit is None:
            continue
        n, rel = hit
        rest = words[i + n :]
        end = next((j for j in range(len(rest)) if _relation_at(rest, j, phrases) and
                    any(gold.categories.get(w, ("",))[0] == "type" for w in rest[:j])), len(rest))  # fmt: skip
        landmark = rest[:end]
        if any(gold.categories.get(w, ("",))[0] == "type" for w in landmark):
            return words[:i], rel, landmark
    return words, None, []


def _meanings(words: Iterable[str], gold: GoldLexicon) -> list[tuple[str, str]]:
    return [gold.categories[w] for w in words if w in gold.categories]


def _holds(scene: Scene, meanings: list[tuple[str, str]]) -> torch.Tensor:
    out = torch.ones(len(scene.objects), dtype=torch.bool)
    for attr, value in meanings:
        out &= gold_category(scene, attr, value)
    return out


def _score_part(scene: Scene, meanings: list[tuple[str, str]], obj: int) -> tuple[int, int, int, int]:
    """(nouns, nouns correct, adjectives, adjectives correct) of one part about object ``obj``."""
    nouns = [(a, v) for a, v in meanings if a == "type"]
    adjs = [(a, v) for a, v in meanings if a != "type"]
    n_ok = sum(bool(gold_category(scene, a, v)[obj]) for a, v in nouns)
    a_ok = sum(bool(gold_category(scene, a, v)[obj]) for a, v in adjs)
    return max(len(nouns), 1), n_ok, len(adjs), a_ok


def judge(text: str, scene: Scene, target: str, gold: GoldLexicon) -> Judgement:
    """Judge one description of object ``target`` (an annotation id) in ``scene``."""
    t = scene.object_index(target)
    tgt_words, rel, lm_words = split_description(text, gold)
    tm, lmm = _meanings(tgt_words, gold), _meanings(lm_words, gold)
    j = Judgement()
    n, n_ok, a, a_ok = _score_part(scene, tm, t)
    j.nouns, j.nouns_correct, j.adjectives, j.adjectives_correct = n, n_ok, a, a_ok
    j.attributes = {f"tg_{PATTERN_CODES[attr]}" for attr, _ in tm}
    denotation = _holds(scene, tm)
    if rel is not None:
        j.relational = True
        j.attributes |= {"rel"} | {f"lm_{PATTERN_CODES[attr]}" for attr, _ in lmm}
        r = gold_relation(scene, rel)
        named = _holds(scene, lmm)  # the objects every landmark word is true of
        best = None
        for lm in range(len(scene.objects)):
            if lm == t:
                continue
            ln, ln_ok, la, la_ok = _score_part(scene, lmm, lm)
            key = (bool(r[t, lm] and named[lm]), bool(r[t, lm]), ln_ok, la_ok)
            if best is None or key > best[0]:
                best = (key, lm, ln, ln_ok, la, la_ok)
        if best is not None:
            (ok, _, _, _), lm, ln, ln_ok, la, la_ok = best
            j.relation_correct = ok
            j.landmark = scene.objects[lm].id
            j.nouns += ln
            j.nouns_correct += ln_ok
            j.adjectives += la
            j.adjectives_correct += la_ok
        else:  # a one-object scene: nothing to relate to
            j.nouns += 1
        denotation &= (r & _holds(scene, lmm)[None, :]).any(dim=1)
    j.unique = bool(denotation[t]) and int(denotation.sum()) == 1
    return j


def dice(a: set[str], b: set[str]) -> float:
    """The Dice coefficient of two attribute sets (1 when both are empty)."""
    if not a and not b:
        return 1.0
    return 2 * len(a & b) / (len(a) + len(b))


def aggregate(judgements: Sequence[tuple[Judgement, float, float | None]]) -> dict[str, float]:
    """Table III's row from (judgement, weight, dice) triples: adjectives and nouns as shares of words,
    relations and nouns+relations as shares of relational descriptions, unique as a share of all, Dice over
    the triples that have one (objects nobody described have no patterns to compare with)."""
    w = sum(wt for _, wt, _ in judgements)
    w_dice = sum(wt for _, wt, d in judgements if d is not None)
    adj = sum(j.adjectives * wt for j, wt, _ in judgements)
    nouns = sum(j.nouns * wt for j, wt, _ in judgements)
    rel = sum(j.relational * wt for j, wt, _ in judgements)
    return {
        "adjectives": sum(j.adjectives_correct * wt for j, wt, _ in judgements) / adj if adj else 0.0,
        "nouns": sum(j.nouns_correct * wt for j, wt, _ in judgements) / nouns if nouns else 0.0,
        "relations": sum(j.relation_correct * wt for j, wt, _ in judgements) / rel if rel else 0.0,
        "nouns_relations": sum(j.nouns_relation_correct * wt for j, wt, _ in judgements) / rel if rel else 0.0,
        "unique": sum(j.unique * wt for j, wt, _ in judgements) / w if w else 0.0,
        "dice": sum(d * wt for _, wt, d in judgements if d is not None) / w_dice if w_dice else 0.0,
        "relational_share": rel / w if w else 0.0,
    }
