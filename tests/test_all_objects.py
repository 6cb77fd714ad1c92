"""The all-objects evaluation and the language-free baseline: templated descriptions are unique and true by
the annotation, the baseline cannot see the words, and a model that always answers the scene's target scores
exactly the share of targets."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
import torch

from lsp_torch.data.corpus import AnnotatedObject, Corpus, Example, Scene
from lsp_torch.data.gold import GoldLexicon, gold_category, gold_relation
from lsp_torch.evaluation.all_objects import SurfaceForms, describe_all, target_of
from lsp_torch.evaluation.baselines import SceneClassifier
from lsp_torch.evaluation.denotation import _AllObjects
from lsp_torch.learning.data import Instance
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.tokens import Token


def _obj(i: int, type_: str, color: str, size: str) -> AnnotatedObject:
    return AnnotatedObject(f"o{i}", type_, color, size, (10 * i, 0, 8, 8))


def _scene(*more: tuple[str, str, str]) -> Scene:
    """Two small blue cubes, one on the red cube; a ball; a large blue cube next to the ball."""
    objects = (_obj(0, "ball", "green", "small"), _obj(1, "cube", "red", "large"), _obj(2, "cube", "blue", "small"),
               _obj(3, "cube", "blue", "small"), _obj(4, "cube", "blue", "large"))  # fmt: skip
    relations = (("o2", "on-top-of", "o1"), ("o4", "next-to", "o0"), *more)
    return Scene("s", Path("s.png"), Path("s.png"), 60, 20, None, "o2", "g", objects, relations,
                 extra={"relations_complete": False})  # fmt: skip


def _corpus(scene: Scene) -> Corpus:
    texts = ["the little blue cube on top of the red box", "the small blue cube on the red cube",
             "the blue block on top of the cube", "the ball", "the small cube on top of the big red cube"]
    examples = [Example(i + 2, "s", str(i), t, "o2") for i, t in enumerate(texts)]
    return Corpus(Path("."), "hand", {"s": scene}, examples, [])


def test_templates_are_unique_and_true_by_the_annotation(gold_lexicon_path: Path) -> None:
    scene = _scene()
    surface = SurfaceForms.from_corpus(_corpus(scene), gold_lexicon_path)
    assert surface.values[("size", "small")] == "small" and surface.relations["on-top-of"] == "on top of"
    got = describe_all(_corpus(scene), ["s"], surface, lambda sid, oid: True)
    texts = {r.object_id: r.text for r in got.rows}
    assert texts == {"o0": "the ball", "o1": "the red cube", "o2": "the cube on top of the red cube",
                     "o4": "the big blue cube"}  # fmt: skip
    assert [(o, why.startswith("no unique phrase")) for _, o, why in got.skipped] == [("o3", True)]
    gold = GoldLexicon.load(gold_lexicon_path)
    for row in got.rows:  # read each description back with the gold lexicon: exactly its object fits
        words = row.text.split()
        end = words.index("the", 1) if row.relational else len(words)
        meanings = [gold.category([w]) for w in words[1:end]]
        n_attr = next((i for i, m in enumerate(meanings) if m is None or m[0] == "location"), len(meanings))
        fits = torch.ones(len(scene.objects), dtype=torch.bool)
        for m in meanings[:n_attr]:
            fits &= gold_category(scene, *m)  # type: ignore[misc]
        if row.relational:
            landmark = scene.object_index(row.landmark)  # type: ignore[arg-type]
            rel = gold.relation(words[1 + n_attr : end])
            assert rel is not None, row.text
            fits &= gold_relation(scene, rel)[:, landmark]
            named = torch.ones(len(scene.objects), dtype=torch.bool)
            for w in words[end + 1 :]:
                named &= gold_category(scene, *gold.category([w]))  # type: ignore[misc]
            assert named.nonzero().flatten().tolist() == [landmark], row.text
        assert fits.nonzero().flatten().tolist() == [scene.object_index(row.object_id)], row.text


def test_templates_use_only_words_the_corpus_uses(gold_lexicon_path: Path) -> None:
    """The second small blue cube is behind the large one, but nobody in the corpus says "behind" (nor "green"):
    it gets no description unless every word of the lexicon is allowed."""
    scene = _scene(("o4", "in-front-of", "o3"))
    surface = SurfaceForms.from_corpus(_corpus(scene), gold_lexicon_path)
    assert "behind" not in surface.relations and ("color", "green") not in surface.values
    assert surface.uses[("relation", "on-top-of")] == 4 and surface.uses[("size", "large")] == 1
    got = describe_all(_corpus(scene), ["s"], surface, lambda sid, oid: True)
    assert "o3" not in {r.object_id for r in got.rows} and [o for _, o, _ in got.skipped] == ["o3"]
    every = SurfaceForms.from_corpus(_corpus(scene), gold_lexicon_path, min_uses=0)
    texts = {r.object_id: r.text for r in describe_all(_corpus(scene), ["s"], every, lambda sid, oid: True).rows}
    assert texts["o3"] == "the cube behind the big blue cube"
    strict = SurfaceForms.from_corpus(_corpus(scene), gold_lexicon_path, min_uses=2)
    assert ("size", "large") not in strict.values and strict.values[("size", "small")] == "small"


def _features(rng: np.random.Generator, n: int) -> SceneFeatures:
    return SceneFeatures(torch.tensor(rng.normal(size=(n, 5)), dtype=torch.float32),
                         torch.tensor(rng.normal(size=(n, n, 3)), dtype=torch.float32), torch.zeros(n, 4),
                         (60, 20))  # fmt: skip


def _instances(rng: np.random.Generator, scenes: list[str], n: int) -> list[Instance]:
    out = []
    for sid in scenes:
        for text in ("the small red ball on the cube", "a blue cube", "the green thing left of it"):
            target = int(rng.integers(n))
            gold = np.zeros(n, dtype=bool)
            gold[target] = True
            toks = tuple(Token(w, w, "NOUN") for w in text.split())
            out.append(Instance(text, toks, sid, gold, target, 1, False, ()))
    return out


def test_the_language_free_baseline_cannot_see_the_words() -> None:
    rng = np.random.default_rng(0)
    features = {f"s{i}": _features(rng, 4) for i in range(12)}
    train, test = _instances(rng, [f"s{i}" for i in range(8)], 4), _instances(rng, [f"s{i}" for i in range(8, 12)], 4)
    normalizer = FeatureNormalizer.fit([features[f"s{i}"] for i in range(8)])
    prior = SceneClassifier(normalizer).fit(train, features)
    shuffle = random.Random(0)

    def scrambled(insts: list[Instance]) -> list[Instance]:
        out = []
        for i in insts:
            toks = list(i.tokens)
            shuffle.shuffle(toks)
            out.append(Instance(" ".join(t.text for t in toks[:2]), tuple(toks[:2]), i.scene_id, i.gold, i.target,
                                i.weight, i.relational, i.rows))  # fmt: skip
        return out

    again = SceneClassifier(normalizer).fit(scrambled(train), features)
    assert prior.accuracy(test, features) == again.accuracy(scrambled(test), features)
    assert [prior.choose(features[s]) for s in features] == [again.choose(features[s]) for s in features]


class _Perceived:
    """Stands in for a perceived scene: annotated object i is segment i."""

    def __init__(self, scene: Scene) -> None:
        self.ids = [o.id for o in scene.objects]
        self.num_segments = len(self.ids)

    def segment_of(self, object_id: str) -> int | None:
        return self.ids.index(object_id) if object_id in self.ids else None


@pytest.mark.parametrize("answer", ["target", "first"])
def test_answering_the_scene_target_scores_the_target_share(gold_lexicon_path: Path, answer: str) -> None:
    scene = _scene()
    corpus = _corpus(scene)
    perceived = {"s": _Perceived(scene)}
    every = _AllObjects(corpus, perceived, gold_lexicon_path, ["always"])
    instances = every.fold(0, {"s"})
    target = perceived["s"].segment_of(target_of(corpus)["s"])
    picks = [target if answer == "target" else 0 for _ in instances]
    every.answer("always", instances, picks)
    report = every.report()["always"]
    share = sum(r.object_id == "o2" for r in every.rows) / len(every.rows)
    if answer == "target":
        assert report["overall"] == pytest.approx(share) and report["target"] == 1.0 and report["non_target"] == 0.0
        assert report["ignores_language"] == 1.0
    else:  # always the first segment: right only for the object that is segment 0
        assert report["overall"] == pytest.approx(1 / len(every.rows)) and report["ignores_language"] == 0.0
    assert report["n"] == 4 and report["skipped"] == 1
    rows = every.report()["rows"]  # every row, with the object's segment, so each error can be read off
    assert len(rows) == 4 and all(r["segment"] == perceived["s"].segment_of(r["object"]) for r in rows)
    assert sum(r["always"] == r["segment"] for r in rows) / len(rows) == pytest.approx(report["overall"])



def test_the_baseline_answers_where_every_pointed_segment_is_alone() -> None:
    """Scenes of one segment (a segmenter that found only the pointed-at object) give one class to learn from."""
    rng = np.random.default_rng(0)
    features = {f"s{i}": _features(rng, 1) for i in range(4)}
    train = _instances(rng, ["s0", "s1", "s2"], 1)
    prior = SceneClassifier(FeatureNormalizer.fit([features[s] for s in ("s0", "s1", "s2")])).fit(train, features)
    assert prior.choose(features["s3"]) == 0 and prior.accuracy(_instances(rng, ["s3"], 1), features) == 1.0
