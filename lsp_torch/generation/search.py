"""Generation by search (section IV): the most probable description under the bigram LM that LSP resolves to
the target.

1. Noun phrases (optional adjectives before a noun) are run through LSP on the scene. A phrase is tried for a
   segment only if each of its words' classifiers fires there, which keeps the number of LSP calls small.
2. For every segment, the most probable phrases that LSP resolves to it (its prediction of one object, as in
   the denotation experiments, so a word is used where it fits this object better than the others), and the
   most probable one whose whole denotation is that segment alone.
3. Relation phrases (mined from the training text, see ``vocabulary``) join the target's phrases to each other
   segment's phrase, with optional articles; all combinations are ranked by the LM, and LSP is run on them in
   that order: the first that LSP resolves to the target and whose whole denotation is the target alone wins
   (else the first that LSP resolves to the target, else the first whose whole denotation holds it). The
   ranking adds to log p(z) the evidence of the classifiers, weighted by ``lsp_weight`` (0 gives the paper's
   LM-only objective): ``Σ log σ(score)`` of the words on the objects they describe, and ``relation_weight``
   times how much more the relation scores on (target, landmark) than on the scene's other pairs (relation
   classifiers fire on most pairs; their ranking of pairs is what they learned). With the LM alone, many phrases
   pass LSP's check and the most frequent words win. ``depth`` > 1 describes landmarks recursively.

Mode ``relational`` (Table III) returns only noun-relation-noun descriptions; ``best`` lets a plain noun phrase
win when it is more probable.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lsp_torch.generation.language_model import BigramLM
from lsp_torch.generation.vocabulary import Vocabulary, build_vocabulary
from lsp_torch.inference.solve import make_solver
from lsp_torch.learning.model import LSPModel
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.lexicon import relation_name

__all__ = ["GenerationSettings", "Description", "Generator", "MODES", "fit_generator"]

MODES = ("relational", "best")


@dataclass(frozen=True)
class GenerationSettings:
    """``conf/generation``."""

    mode: str = "relational"
    depth: int = 1
    max_adjectives: int = 2
    phrases_per_segment: int = 4  # noun phrases kept per segment for combinations
    target_articles: tuple[str, ...] = ("", "the", "a")
    landmark_articles: tuple[str, ...] = ("the", "a")
    max_checks: int = 60  # LSP runs on full descriptions per target
    max_phrase_checks: int = 20  # LSP runs on noun phrases per segment
    lm_interpolation: float = 0.8
    min_count: int = 2  # rarer words are not generated
    min_relation_count: int = 5  # rarer relation phrases are not generated
    prefilter: bool = True  # try a phrase on a segment only where its words' classifiers fire
    solver: str = "highs"  # LSP's inference during the search: a vertex solver needs no compilation per new shape
    lsp_weight: float = 30.0  # weight of the classifiers' evidence next to log p(z); 0: the paper's LM only
    relation_weight: float = 1.0  # the relation's contrast against the scene's other pairs, relative to the words

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"generation mode must be one of {MODES}, got {self.mode!r}")
        if self.depth < 1:
            raise ValueError(f"generation depth must be >= 1, got {self.depth}")


@dataclass
class Description:
    """A generated description and what LSP makes of it."""

    words: tuple[str, ...]
    logprob: float
    denotation: np.ndarray  # bool [E]: LSP's highest-scoring denotation (whole, not one object)
    target: int
    landmark: int | None = None
    parts: dict[str, tuple[str, ...]] = field(default_factory=dict)  # target / relation / landmark words

    @property
    def text(self) -> str:
        return " ".join(self.words)

    @property
    def unique(self) -> bool:
        return bool(self.denotation[self.target]) and int(self.denotation.sum()) == 1

    @property
    def relational(self) -> bool:
        return self.landmark is not None


class _Scene:
    """LSP's view of one scene during one search: instance scores and memoised denotations."""

    def __init__(self, model: LSPModel, vocab: Vocabulary, features: SceneFeatures) -> None:
        self.model, self.vocab, self.features = model, vocab, features
        self.scores = model.numpy_scores(features)
        self.num_segments = features.num_segments
        self._memo: dict[tuple[str, ...], np.ndarray | None] = {}
        self.calls = 0

    def fires(self, predicate: str) -> np.ndarray:
        idx = self.model.grounding.cat_index.get(predicate)
        if idx is None:
            return np.zeros(self.num_segments, dtype=bool)
        return self.scores[0][idx] > 0

    def denote(self, words: tuple[str, ...], one_object: bool = False) -> np.ndarray | None:
        """LSP's highest-scoring denotation: the whole set, or (``one_object``) the single object LSP picks, as
        in the denotation experiments."""
        key = (words, one_object)
        if key not in self._memo:
            self.calls += 1
            toks = tuple(self.vocab.token(w) for w in words)
            d = self.model.predict(toks, self.features, one_object=one_object, scores=self.scores)
            self._memo[key] = None if d is None else d.denotation
        return self._memo[key]

    def resolves(self, words: tuple[str, ...], segment: int) -> tuple[bool, np.ndarray | None]:
        """Whether LSP picks ``segment`` for the words (its prediction of one object), and the whole denotation."""
        one = self.denote(words, one_object=True)
        if one is None or not one[segment]:
            return False, None
        return True, self.denote(words)


class Generator:
    """Describes segments of scenes with one trained model, its fold's LM and vocabulary."""

    def __init__(self, model: LSPModel, lm: BigramLM, vocab: Vocabulary, settings: GenerationSettings) -> None:
        if settings.solver != model.solver.name:
            model = copy.copy(model)  # the same parameters and structures, another inference back end
            model.solver = make_solver(settings.solver)
        self.model, self.lm, self.vocab, self.settings = model, lm, vocab, settings
        self._phrases = self._noun_phrases()
        # the relation predicates each relation phrase means, as the parser reads it
        self.relation_predicates = {rel: self._relation_predicates(rel) for rel, _ in vocab.relation_phrases}

    def _predicates(self, words: tuple[str, ...]) -> tuple[str, ...]:
        """Category predicates of a noun phrase's words (articles and unknown words have none)."""
        return tuple(p for w in words if (p := self.vocab.adjectives.get(w) or self.vocab.nouns.get(w)))

    def _noun_phrases(self) -> list[tuple[tuple[str, ...], tuple[str, ...]]]:
        """(words, predicates) of every adjective/noun phrase, most probable first."""
        out = []
        adjs = sorted(self.vocab.adjectives)
        for noun, npred in sorted(self.vocab.nouns.items()):
            for n in range(self.settings.max_adjectives + 1):
                for combo in itertools.permutations(adjs, n):
                    if any(self.lm.bigrams.get(pair, 0) == 0 for pair in zip(combo, combo[1:], strict=False)):
                        continue  # adjective sequences people used ("small red", never "blue red")
                    preds = tuple(self.vocab.adjectives[a] for a in combo) + (npred,)
                    if len(set(preds)) == len(preds):
                        out.append(((*combo, noun), preds))
        out.sort(key=lambda wp: -self.lm.logprob(wp[0]))
        return out

    def _relation_predicates(self, rel: tuple[str, ...]) -> tuple[str, ...]:
        """The relation predicates of the parser's best parse of "<noun> <rel> the <noun>": "front-rel" for "in
        front of", not the weak "in-rel" and "of-rel" its other words could carry. Without a parse, every
        relation predicate of the phrase's words."""
        index = self.model.grounding.rel_index
        noun = max(self.vocab.nouns, key=lambda w: self.lm.unigrams.get(w, 0), default=None)
        if noun is not None:
            cands = self.model.candidates(tuple(self.vocab.token(w) for w in (noun, *rel, "the", noun)), 1)
            if cands and (used := tuple(r for r in cands[0].graph.relations if r in index)):
                return used
        return tuple(r for w in rel if (r := relation_name(self.vocab.token(w).lemma)) in index)

    def _word_evidence(self, scene: _Scene, preds: tuple[str, ...]) -> np.ndarray:
        """``[E]``: how likely all of a phrase's predicates hold of each segment, ``Σ log σ(score)``: a word the
        classifier barely accepts costs more than one it is sure of, and every word costs something."""
        idx = [self.model.grounding.cat_index[p] for p in preds if p in self.model.grounding.cat_index]
        if not idx:
            return np.zeros(scene.num_segments)
        return -np.logaddexp(0.0, -scene.scores[0][idx]).sum(axis=0)

    def _relation_evidence(self, scene: _Scene, rel: tuple[str, ...], a: int, b: int) -> float:
        """How much more (a, b) scores for a relation phrase's predicates than the scene's other pairs."""
        names = self.relation_predicates.get(rel) or self._relation_predicates(rel)
        idx = [self.model.grounding.rel_index[r] for r in names]
        E = scene.num_segments
        if not idx or E < 3:
            return 0.0
        r = scene.scores[1][idx]
        off = ~np.eye(E, dtype=bool)
        mean_other = (r[:, off].sum(axis=1) - r[:, a, b]) / (off.sum() - 1)
        return float((r[:, a, b] - mean_other).mean())

    def _segment_phrases(self, scene: _Scene) -> tuple[dict[int, list], dict[int, tuple | None], dict[int, list]]:
        """Per segment: the best phrases (LM plus weighted evidence) that LSP resolves to it, the best one
        whose whole denotation is that segment alone, and, where none holds it, the best phrases unchecked (a
        target no noun phrase picks out alone may still be picked out by a relation to a landmark)."""
        E = scene.num_segments
        s = self.settings
        fires = {p: scene.fires(p) for _, preds in self._phrases for p in preds}
        lm = np.array([self.lm.logprob(w) for w, _ in self._phrases])
        evidence = np.stack([self._word_evidence(scene, preds) for _, preds in self._phrases])  # [P, E]
        contains: dict[int, list] = {e: [] for e in range(E)}
        unique: dict[int, tuple | None] = {e: None for e in range(E)}
        guesses: dict[int, list] = {e: [] for e in range(E)}
        for e in range(E):
            order = np.argsort(-(lm + s.lsp_weight * evidence[:, e]), kind="stable")
            checks = 0
            for i in order:
                words, preds = self._phrases[i]
                if s.prefilter and not all(fires[p][e] for p in preds):
                    continue
                if checks >= s.max_phrase_checks or (len(contains[e]) >= s.phrases_per_segment
                                                     and unique[e] is not None):  # fmt: skip
                    break
                checks += 1
                one = scene.denote(words, one_object=True)
                if one is None or not one[e]:
                    continue
                if len(contains[e]) < s.phrases_per_segment:
                    contains[e].append(words)
                if unique[e] is None:
                    d = scene.denote(words)
                    if d is not None and d[e] and d.sum() == 1:
                        unique[e] = words
            if not contains[e]:  # no classifier fires here (an untrained model): LSP's word, unfiltered
                for i in order[: s.max_phrase_checks]:
                    words = self._phrases[i][0]
                    one, whole = scene.denote(words, one_object=True), scene.denote(words)
                    if (one is not None and one[e]) or (whole is not None and whole[e]):
                        contains[e].append(words)
                        break
            if not contains[e]:
                guesses[e] = [self._phrases[i][0] for i in order[: s.phrases_per_segment]]
        return contains, unique, guesses

    def _landmark_options(self, scene: _Scene, e: int, contains: dict, unique: dict, depth: int) -> list:
        """Descriptions of a landmark: its unique phrase and its most probable ones (the ranking weighs a
        unique phrase's weaker words against the others), recursively relational ones when depth allows."""
        opts = list(dict.fromkeys(([unique[e]] if unique[e] is not None else []) + contains[e][:2]))
        out = [(tuple(opts_w), None) for opts_w in opts]
        if depth > 1:
            for d in self._search(scene, e, depth - 1, contains, unique, relational=True, limit=2):
                out.append((d.words, d))
        return out

    def _search(
        self, scene: _Scene, target: int, depth: int, contains: dict, unique: dict, relational: bool, limit: int = 1
    ) -> list[Description]:
        s = self.settings
        cands: list[tuple[float, tuple[str, ...], int | None, dict]] = []
        for np_words in contains[target]:
            for art in s.target_articles:
                head = ((art,) if art else ()) + np_words
                ev_head = self._word_evidence(scene, self._predicates(np_words))[target]
                if not relational:
                    cands.append((self.lm.logprob(head) + s.lsp_weight * ev_head, head, None, {"target": head}))
                for rel, _ in self.vocab.relation_phrases:
                    for lm_e in range(scene.num_segments):
                        if lm_e == target:
                            continue
                        ev_rel = s.relation_weight * self._relation_evidence(scene, rel, target, lm_e)
                        for lm_words, _ in self._landmark_options(scene, lm_e, contains, unique, depth):
                            ev_lm = self._word_evidence(scene, self._predicates(lm_words))[lm_e]
                            for lart in s.landmark_articles:
                                tail = ((lart,) if lart else ()) + lm_words
                                words = head + rel + tail
                                parts = {"target": head, "relation": rel, "landmark": tail}
                                key = self.lm.logprob(words) + s.lsp_weight * (ev_head + ev_rel + ev_lm)
                                cands.append((key, words, lm_e, parts))
        cands.sort(key=lambda c: -c[0])
        found: list[Description] = []
        fallback: Description | None = None
        for _, words, lm_e, parts in cands[: s.max_checks]:
            ok, d = scene.resolves(words, target)
            if not ok or d is None or not d[target]:
                continue
            desc = Description(words, self.lm.logprob(words), d, target, lm_e, parts)
            if desc.unique:
                found.append(desc)
                if len(found) >= limit:
                    break
            elif fallback is None:
                fallback = desc
        if not found and fallback is not None:
            found.append(fallback)
        if not found:  # nothing LSP picks the target for: the first whose whole denotation holds it
            for _, words, lm_e, parts in cands[: s.max_checks]:
                d = scene.denote(words)
                if d is not None and d[target]:
                    found.append(Description(words, self.lm.logprob(words), d, target, lm_e, parts))
                    break
        return found

    def describe(self, features: SceneFeatures, target: int) -> Description | None:
        """The most probable description of segment ``target`` that LSP resolves to it (None if none)."""
        if not 0 <= target < features.num_segments:
            raise ValueError(f"target segment {target} out of range (the scene has {features.num_segments})")
        if not self._phrases:
            return None  # no noun seen often enough to describe anything with (a model that has just started)
        scene = _Scene(self.model, self.vocab, features)
        contains, unique, guesses = self._segment_phrases(scene)
        if not contains[target]:  # only a description as a whole, checked below, can pick the target out
            contains = {**contains, target: guesses[target]}
        if features.num_segments < 2 and self.settings.mode == "relational":
            relational = False  # nothing to relate to
        else:
            relational = self.settings.mode == "relational"
        got = self._search(scene, target, self.settings.depth, contains, unique, relational)
        if not got and relational:
            got = self._search(scene, target, self.settings.depth, contains, unique, relational=False)
        return got[0] if got else None


def fit_generator(model: LSPModel, utterances: Sequence, settings: GenerationSettings) -> Generator:
    """A generator for a fold: the LM and vocabulary from the fold's training utterances (token tuples)."""
    lm = BigramLM([[t.text.lower() for t in toks] for toks in utterances], settings.lm_interpolation)
    vocab = build_vocabulary(utterances, model.lexicon, settings.min_count,
                             min_relation_count=settings.min_relation_count)  # fmt: skip
    return Generator(model, lm, vocab, settings)
