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


@pytest.mark.parametrize("rule", ["explained", "youden"])
def test_a_word_that_fires_on_every_object_is_brought_back_by_the_presuppositions_of_its_descriptions(rule):
    """"cube" is said only in "the cube" and "the red cube" (landmarks; object 1 of each scene). Raised by 3, it is
    true of every object; calibration puts it back between the cubes and the balls, in every scene, and moves
    nothing else's ranking: by the objects the presuppositions make false, or by the relied-on cubes against
    every object."""
    scenes, insts, model, trainer = _trained()
    before = _scores(model, scenes, "cube")
    assert (before[:, 1] > 0).all() and (before[:, [0, 2]] < 0).all()  # learned right, at this threshold
    with torch.no_grad():
        model.grounding.cat_bias[model.grounding.cat_index["cube"]] += 3.0
    assert (_scores(model, scenes, "cube") > 0).all()
    report = calibrate(model, insts, partial(_cached, trainer._chart(insts)), scenes.__getitem__,
                       CalibrationSettings(rounds=2, relations=False, rule=rule))  # fmt: skip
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


def test_the_balanced_shift_weighs_the_two_labels_alike():
    s, y = np.array([-1.0, 0.5, 1.0, 1.5, 2.0, 3.0]), np.array([0, 0, 0, 0, 0, 1], bool)
    assert best_shift(s, y) == pytest.approx(-2.5)  # one positive among five: most labels agree above all
    assert best_shift(s, y, balanced=True) == pytest.approx(-2.5)  # separable: the same threshold
    s, y = np.array([-1.0, 0.5, 1.0, 2.0, 2.5, 3.0, 4.0]), np.array([0, 0, 0, 1, 0, 0, 1], bool)
    assert best_shift(s, y) == pytest.approx(-3.5)  # 6 of 7 right with the positive at 2.0 called false
    # both positives true with two of five negatives (1 - 2/5) beats one of two with none (1/2 - 0)
    assert best_shift(s, y, balanced=True) == pytest.approx(-1.5)


def test_youden_makes_a_relation_false_of_the_pairs_no_description_rules_out():
    """Trained on "the ball beside the cube" (one of two balls), "beside" holds of the far ball and the cube in a
    scene whose descriptions never made it false there. Raised by 3 and calibrated, the explained rule puts it
    back where it was, true of that pair still; the Youden rule reads the relied-on pairs against all pairs of the
    training scenes and makes it false of the far ball in every scene, the pointed-at ball still beside its cube."""
    scenes, insts, model = _world()
    trainer = Trainer(model, TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0))
    trainer.fit(insts, scenes)
    trained = _scores(model, scenes, "beside-rel")
    assert (trained[:, 0, 1] > 0).all() and (trained[:, 2, 1] > 0).any()
    with torch.no_grad():
        model.grounding.rel_bias[model.grounding.rel_index["beside-rel"]] += 3.0
    chart = partial(_cached, trainer._chart(insts))
    calibrate(model, insts, chart, scenes.__getitem__, CalibrationSettings(rounds=2, categories=False))
    explained = _scores(model, scenes, "beside-rel")
    assert (explained[:, 0, 1] > 0).all() and (explained[:, 2, 1] > 0).any()
    balls = _scores(model, scenes, "ball")
    report = calibrate(model, insts, chart, scenes.__getitem__,
                       CalibrationSettings(rounds=2, categories=False, rule="youden"))  # fmt: skip
    after = _scores(model, scenes, "beside-rel")
    assert (after[:, 0, 1] > 0).all() and (after[:, 2, 1] < 0).all()
    assert report.shifts["beside-rel"] < 0 and "ball" not in report.shifts
    assert np.array_equal(_scores(model, scenes, "ball"), balls)  # categories: not moved


def test_an_unknown_rule_is_refused():
    with pytest.raises(ValueError, match="rule"):
        CalibrationSettings(rule="mean")
