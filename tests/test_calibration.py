"""Calibration (``trainer.calibration``): biases moved to the thresholds the training explanations imply."""

from functools import partial

import numpy as np
import pytest
import torch

from lsp_torch.learning.calibration import CalibrationSettings, best_shift, calibrate
from lsp_torch.learning.model import LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import Trainer, TrainerSettings, _cached
from lsp_torch.semantics.lexicon import induce_lexicon
from tests.test_exclusivity import _landmark_world
from tests.test_explanation_labels import _world


def test_the_shift_puts_the_threshold_halfway_between_the_labels_it_separates():
    assert best_shift(np.array([-1.0, 0.5, 1.0, 2.0]), np.array([0, 0, 0, 1], bool)) == pytest.approx(-1.5)
    assert best_shift(np.array([-2.0, -1.0, 0.5]), np.array([0, 1, 1], bool)) == pytest.approx(1.5)
    assert best_shift(np.array([-1.0, 0.5, 1.0, 2.0]), np.array([0, 1, 1, 1], bool)) == 0.0  # already right
    # thresholds that only tie zero's agreement (2 of 4, below -2 and above 2) do not move it
    assert best_shift(np.array([-2.0, -1.0, 1.0, 2.0]), np.array([1, 0, 1, 0], bool)) == 0.0
    assert best_shift(np.array([]), np.array([], bool)) == 0.0


def _trained() -> tuple[dict, list, LSPModel, Trainer]:
    scenes, insts = _landmark_world()
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    trainer = Trainer(model, TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0))
    trainer.fit(insts, scenes)
    return scenes, insts, model, trainer


def _scores(model: LSPModel, scenes: dict, word: str) -> np.ndarray:
    """``[scene, object]`` (categories) or ``[scene, first, second]`` (relations) scores of one predicate."""
    g = model.grounding
    with torch.no_grad():
        if word in g.cat_index:
            return np.array([model.scene_scores(scenes[s])[0][g.cat_index[word]].numpy() for s in sorted(scenes)])
        return np.array([model.scene_scores(scenes[s])[1][g.rel_index[word]].numpy() for s in sorted(scenes)])


def test_a_word_that_fires_on_every_object_is_brought_back_by_the_presuppositions_of_its_descriptions():
    """"cube" is said only in "the cube" and "the red cube" (landmarks; object 1 of each scene). Raised by 3, it is
    true of every object; calibration puts it back between the cubes and the balls, in every scene, and moves
    nothing else's ranking."""
    scenes, insts, model, trainer = _trained()
    before = _scores(model, scenes, "cube")
    assert (before[:, 1] > 0).all() and (before[:, [0, 2]] < 0).all()  # learned right, at this threshold
    with torch.no_grad():
        model.grounding.cat_bias[model.grounding.cat_index["cube"]] += 3.0
    assert (_scores(model, scenes, "cube") > 0).all()
    report = calibrate(model, insts, partial(_cached, trainer._chart(insts)), scenes.__getitem__,
                       CalibrationSettings(rounds=2, relations=False))  # fmt: skip
    after = _scores(model, scenes, "cube")
    assert (after[:, 1] > 0).all() and (after[:, [0, 2]] < 0).all()
    assert np.allclose(after - before, (after - before).flat[0], atol=1e-5)  # one shift: no ranking changed
    assert report.shifts["cube"] < -2.0 and report.rounds[0]["agreement_after"] > report.rounds[0]["agreement_before"]


def test_a_relation_true_of_every_pair_is_made_false_of_the_pairs_a_the_rules_out():
    """"the ball beside the cube" is one of two balls: raised by 3, "beside" holds of the far ball and the cube as
    well; calibration makes it false there again, in the scenes where training had, while the pointed-at ball
    stays beside its cube."""
    scenes, insts, model = _world()
    trainer = Trainer(model, TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0))
    trainer.fit(insts, scenes)
    trained = _scores(model, scenes, "beside-rel")
    assert (trained[:, 0, 1] > 0).all() and (trained[:, 2, 1] < 0).sum() >= 6
    with torch.no_grad():
        model.grounding.rel_bias[model.grounding.rel_index["beside-rel"]] += 3.0
    assert (_scores(model, scenes, "beside-rel")[:, 2, 1] > 0).all()
    calibrate(model, insts, partial(_cached, trainer._chart(insts)), scenes.__getitem__, CalibrationSettings(rounds=2))
    after = _scores(model, scenes, "beside-rel")
    assert (after[:, 0, 1] > 0).all() and ((after[:, 2, 1] < 0) == (trained[:, 2, 1] < 0)).all()
