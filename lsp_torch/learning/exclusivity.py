"""Mutual exclusivity: words of one kind that never describe one object should not both be true of one object.

People describe the object they were shown, and in real corpora that object is of a few kinds only: in GRE3D3's
held-out sibling every target is a ball, and "cube" is said only of landmarks. The presuppositions constrain
which landmark a "the cube" picks, but nothing says that "cube" is false of the balls, and the learned "cube"
fires on them. Children assume that two object words name different things unless the evidence says otherwise
(Markman's mutual exclusivity); this is that assumption, made from the training utterances alone.

What is said of one object: the words of an utterance's first noun phrase are said of the pointed-at object;
the words of a later noun phrase are said of one landmark, the same for every utterance with that pointed-at
object and the same words between the phrases ("the ball on the cube", "the sphere on the square": one object
is the cube and the square). Two predicates are *compatible* when, summed over objects, the smaller of their
counts on each object is at least ``tolerance`` of the rarer one's uses, and at least one: a target that 28 people
call a ball and one, in a phrase the tagger glued together ("yellow ball ontop orange cube"), a cube does not
make the two compatible; one that 20 call a ball and 8 a sphere does.

Which words compete (each used at least ``min_count`` times):
- object nouns: nouns that head at least ``min_count`` noun phrases, are the head in all but ``function_share``
  of their uses (not "orange" of "the orange mug", which the tagger calls a proper noun), and are followed by
  "of" and tagged as an adjective in fewer than that share: so "cube", "ball", "box", "table", and not the
  nouns of complex prepositions ("on top of", "in front of", "to the left of", "on the right");
- adjectives that modify object nouns at least ``min_count`` times (not "left" of "the left hand side") and are
  of one dimension: never in one phrase, and both in phrases with a third adjective ("small" with
  "green" and with "red": "green" and "red" compete; "big" and "blue" share no such partner).
Incompatible competing pairs are *exclusive*. Training adds, for every segment of every scene of a batch and every
exclusive pair, the hinge ``max(0, min(s_a, s_b) + margin)``: at least one of the two is false of each object,
and it is the one the classifiers trust less, so a well-learned "ball" pushes "cube" down on balls and leaves it
alone on cubes. It uses every object of the training scenes, including those nobody pointed at.

Relations compete the same way over ordered pairs (``relations``, its own weight): the relation words of an
utterance after its first noun phrase (outside noun phrases, or in one followed by "of": "top" of "on top of")
are said of the pair (pointed-at object, the object its last noun phrase
names), the same pair for every utterance with that pointed-at object and those last words. GRE3D3's people say
"in front of" and "on top of" of one pair once in 71 uses: on every pair of a training scene the one the
classifiers trust less of the two is pushed false, so "on" learns that a ball in front of a cube is not on it,
which no utterance says (the structured hinge compares pairs of one scene, all of them "on" or none).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

import torch

from lsp_torch.learning.data import Instance
from lsp_torch.semantics.lexicon import NOUN_TAGS, Lexicon, relation_name
from lsp_torch.semantics.notation import predicate_name
from lsp_torch.semantics.phrases import noun_phrases

__all__ = ["ExclusivitySettings", "ExclusivityPrior", "RelationExclusivityPrior", "exclusive_pairs",
           "exclusive_relation_pairs", "object_modifiers", "object_nouns"]

@dataclass(frozen=True)
class ExclusivitySettings:
    """``conf/trainer`` ``exclusivity`` (the defaults are conf's, held equal by a test)."""

    weight: float = 0.0  # 0: off (the paper's learner)
    margin: float = 1.0
    min_count: int = 5
    tolerance: float = 0.05
    function_share: float = 0.2
    warmup: int = 0  # epochs trained without the prior, so that a landmark's own word is learned first
    relations: float = 0.0  # weight of the relation pairs' hinge (0: off; the same margin and counts)


def _said_of(instances: Iterable[Instance], lexicon: Lexicon) -> tuple[list[Counter], Counter, dict[str, Counter]]:
    """How often each predicate is said of each object, each predicate's use count, and its POS tags."""
    objects: dict[tuple, Counter] = {}
    uses: Counter = Counter()
    pos: dict[str, Counter] = {}
    for inst in instances:
        pointed = int(inst.gold.argmax()) if inst.gold is not None and inst.gold.sum() == 1 else None
        toks = inst.tokens
        previous = 0
        for n, (start, end) in enumerate(noun_phrases(toks)):
            preds: Counter = Counter()
            for t in toks[start:end]:
                name = predicate_name(t.lemma)
                if name in lexicon.categories:
                    preds[name] = inst.weight
                    uses[name] += inst.weight
                    pos.setdefault(name, Counter())[t.pos] += inst.weight
            between = tuple(t.lemma for t in toks[previous:start]) if n else ()
            key = (inst.scene_id, pointed, n > 0, between) if pointed is not None else (id(inst), n)
            objects.setdefault(key, Counter()).update(preds)
            previous = end
    return list(objects.values()), uses, pos


def _relations_said_of(instances: Iterable[Instance], lexicon: Lexicon) -> tuple[list[Counter], Counter]:
    """How often each relation predicate is said of each (pointed-at object, last noun phrase) pair, and its uses."""
    pairs: dict[tuple, Counter] = {}
    uses: Counter = Counter()
    for inst in instances:
        if inst.gold is None or inst.gold.sum() != 1:
            continue
        phrases = noun_phrases(inst.tokens)
        if len(phrases) < 2:
            continue
        toks = inst.tokens
        inside = {k for start, end in phrases for k in range(start, end)}
        preposition = {k for start, end in phrases if end < len(toks) and toks[end].lemma == "of"
                       for k in range(start, end)}  # "top" of "on top of", "left" of "to the left of"  # fmt: skip
        words = [t for k, t in enumerate(toks) if k >= phrases[0][1] and (k not in inside or k in preposition)]
        said = {relation_name(t.lemma) for t in words} & set(lexicon.relations)
        last = tuple(t.lemma for t in toks[phrases[-1][0] : phrases[-1][1]])
        counts = pairs.setdefault((inst.scene_id, int(inst.gold.argmax()), last), Counter())
        for r in said:
            counts[r] += inst.weight
            uses[r] += inst.weight
    return list(pairs.values()), uses


def _compatible(said: Iterable[Counter], uses: Counter, tolerance: float) -> Callable[[str, str], bool]:
    """Whether two predicates are said of one thing often enough (by the module's rule) to be compatible."""
    together: Counter = Counter()
    for counts in said:
        for a, b in combinations(sorted(counts), 2):
            together[(a, b)] += min(counts[a], counts[b])

    def compatible(a: str, b: str) -> bool:
        n = together[(a, b)]
        return n >= 1 and n >= tolerance * min(uses[a], uses[b])

    return compatible


def exclusive_relation_pairs(instances: Sequence[Instance], lexicon: Lexicon, settings: ExclusivitySettings
                             ) -> list[tuple[str, str]]:  # fmt: skip
    """The exclusive relation-predicate pairs of a training set (sorted, ``a < b`` in each)."""
    said, uses = _relations_said_of(instances, lexicon)
    compatible = _compatible(said, uses, settings.tolerance)
    common = sorted(r for r, n in uses.items() if n >= settings.min_count)
    return [(a, b) for a, b in combinations(common, 2) if not compatible(a, b)]


def object_nouns(instances: Sequence[Instance], lexicon: Lexicon, settings: ExclusivitySettings) -> set[str]:
    """The category predicates of a training set that are object nouns (by the rule above)."""
    _, uses, pos = _said_of(instances, lexicon)
    return _object_nouns(instances, uses, pos, settings)[0]


def _object_nouns(instances: Sequence[Instance], uses: Counter, pos: dict[str, Counter], settings: ExclusivitySettings
                  ) -> tuple[set[str], list[tuple[str, list[str], bool]]]:  # fmt: skip
    """Object nouns, and every noun phrase's (head, modifiers before it, "of" after it)."""
    m = settings.min_count
    tag = {p: c.most_common(1)[0][0] for p, c in pos.items()}
    heads: list[tuple[str, list[str], bool]] = []  # (head noun, the modifiers before it, "of" after it)
    for inst in instances:
        for start, end in noun_phrases(inst.tokens):
            toks = inst.tokens[start:end]
            last = max(k for k, t in enumerate(toks) if t.pos in NOUN_TAGS)
            mods = [predicate_name(t.lemma) for t in toks[:last] if t.pos in ("ADJ", "PROPN")]
            of = end < len(inst.tokens) and inst.tokens[end].lemma == "of"
            heads += [(predicate_name(toks[last].lemma), mods, of)] * inst.weight
    headed = Counter(h for h, _, _ in heads)
    before_of = Counter(h for h, _, of in heads if of)
    share = settings.function_share

    def object_noun(p: str) -> bool:
        if tag[p] not in NOUN_TAGS or uses[p] < m:
            return False
        function_word = before_of[p] >= share * headed[p] or pos[p]["ADJ"] >= share * uses[p]
        modifier = headed[p] < (1 - share) * uses[p]  # "orange" of "the orange mug", tagged a proper noun
        return not (function_word or modifier) and headed[p] >= m

    return {p for p in tag if object_noun(p)}, heads


def object_modifiers(instances: Sequence[Instance], lexicon: Lexicon, settings: ExclusivitySettings) -> set[str]:
    """The category predicates of a training set that modify object nouns (``min_count`` times, before the head, as
    an adjective or a proper noun: "orange" is tagged one) and are no object nouns themselves."""
    _, uses, pos = _said_of(instances, lexicon)
    nouns, heads = _object_nouns(instances, uses, pos, settings)
    return _modifiers(nouns, heads, settings.min_count)


def _modifiers(nouns: set[str], heads: list[tuple[str, list[str], bool]], m: int) -> set[str]:
    of_objects = Counter(a for h, mods, _ in heads if h in nouns for a in set(mods))
    return {a for a, n in of_objects.items() if n >= m and a not in nouns}


def exclusive_pairs(instances: Sequence[Instance], lexicon: Lexicon, settings: ExclusivitySettings
                    ) -> list[tuple[str, str]]:  # fmt: skip
    """The exclusive category-predicate pairs of a training set (sorted, ``a < b`` in each)."""
    said, uses, pos = _said_of(instances, lexicon)
    m = settings.min_count
    tag = {p: c.most_common(1)[0][0] for p, c in pos.items()}
    nouns, heads = _object_nouns(instances, uses, pos, settings)
    adjectives = {a for a in _modifiers(nouns, heads, m) if tag.get(a) == "ADJ" and uses[a] >= m}
    in_phrase: Counter = Counter()
    for _, mods, _ in heads:
        in_phrase.update(combinations(sorted(set(mods)), 2))
    compatible = _compatible(said, uses, settings.tolerance)
    partners = {a: {b for b in adjectives if b != a and in_phrase[tuple(sorted((a, b)))]} for a in adjectives}
    pairs = [(a, b) for a, b in combinations(sorted(nouns), 2) if not compatible(a, b)]
    pairs += [(a, b) for a, b in combinations(sorted(adjectives), 2)
              if not in_phrase[(a, b)] and partners[a] & partners[b] and not compatible(a, b)]  # fmt: skip
    return sorted(pairs)


class ExclusivityPrior:
    """The hinge of exclusive pairs on one scene's category scores ``[C, E]`` (mean over segments, summed over
    pairs, times the weight)."""

    def __init__(self, pairs: Sequence[tuple[str, str]], index: dict[str, int], settings: ExclusivitySettings) -> None:
        self.pairs = list(pairs)
        self.settings = settings
        self._a = torch.tensor([index[a] for a, _ in pairs], dtype=torch.long)
        self._b = torch.tensor([index[b] for _, b in pairs], dtype=torch.long)

    def __call__(self, cat_scores: torch.Tensor) -> torch.Tensor:
        if not self.pairs or self.settings.weight == 0:
            return torch.zeros(())
        both = torch.minimum(cat_scores[self._a], cat_scores[self._b])  # [P, E]
        return self.settings.weight * torch.clamp(both + self.settings.margin, min=0.0).mean(dim=1).sum()


class RelationExclusivityPrior(ExclusivityPrior):
    """The hinge of exclusive relation pairs on one scene's relation scores ``[R, E, E]`` (mean over the ordered
    pairs of distinct segments, summed over relation pairs, times ``relations``); ``index`` is the relations'."""

    def __call__(self, rel_scores: torch.Tensor) -> torch.Tensor:
        n = rel_scores.shape[1]
        if not self.pairs or self.settings.relations == 0 or n < 2:
            return torch.zeros(())
        off_diagonal = ~torch.eye(n, dtype=torch.bool)
        both = torch.minimum(rel_scores[self._a], rel_scores[self._b])[:, off_diagonal]  # [P, E(E-1)]
        return self.settings.relations * torch.clamp(both + self.settings.margin, min=0.0).mean(dim=1).sum()
