"""Baselines and the first-noun-phrase extraction of Table II."""

import pytest

from lsp_torch.data import make_folds
from lsp_torch.evaluation.baselines import PhraseSVM, memorise_accuracy, random_accuracy
from lsp_torch.learning.data import make_instances
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.perception.scene import Perceiver
from lsp_torch.semantics.phrases import first_noun_phrase
from lsp_torch.semantics.tokens import tokenize


@pytest.mark.parametrize(
    "text,np",
    [
        ("small green ball on top of the blue cube", "small green ball"),
        ("there is a mug on the table", "a mug"),
        ("this is the green book", "the green book"),
        ("pick up the small blue ball", "the small blue ball"),
        ("red ball infront of teh large yellow cube", "red ball"),
        ("ball", "ball"),
    ],
)
def test_first_noun_phrase(text, np):
    assert " ".join(t.text for t in first_noun_phrase(tokenize(text))) == np


@pytest.fixture(scope="module")
def perceived(gre3d3, tmp_path_factory):
    per = Perceiver(cache_dir=tmp_path_factory.mktemp("cache"))
    return {sid: per(s) for sid, s in gre3d3.scenes.items()}


def test_memorise_solves_participant_split_but_not_scene_split(gre3d3, perceived):
    feats = {sid: p.features for sid, p in perceived.items()}
    scores = {}
    for split in ("participant", "scene"):
        f = make_folds(gre3d3, split, 5, seed=0)[0]
        train, test = make_instances(gre3d3, f.train, perceived), make_instances(gre3d3, f.test, perceived)
        scores[split] = memorise_accuracy(train, test, feats)
        assert random_accuracy(test, feats) == pytest.approx(1 / 3)
    assert scores["participant"] == 1.0
    assert scores["scene"] == pytest.approx(1 / 3)


def test_phrase_svm_learns_seen_phrases(gre3d3, perceived):
    feats = {sid: p.features for sid, p in perceived.items()}
    f = make_folds(gre3d3, "participant", 5, seed=0)[0]
    train, test = make_instances(gre3d3, f.train, perceived), make_instances(gre3d3, f.test, perceived)
    svm = PhraseSVM(FeatureNormalizer.fit(feats.values())).fit(train, feats)
    assert "blue cube" in svm.models
    assert svm.accuracy(test, feats) > 0.7  # phrases and scenes seen in training (chance: 1/3)
