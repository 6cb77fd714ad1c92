"""Every object is of some kind: a landmark noun learned only from cubes that carry a ball is still true of a bare
cube, where the paper's learner leaves it near zero; the prior pushes only each segment's best noun."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from toy_scenes import pointed, toy_features

from lsp_torch.generation.search import GenerationSettings
from lsp_torch.interactive.learner import OnlineLearner, OnlineSettings, Taught, empty_model
from lsp_torch.learning.data import Instance
from lsp_torch.learning.model import LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.object_kind import ObjectKindPrior, ObjectKindSettings
from lsp_torch.learning.shape_bias import ShapeBiasSettings
from lsp_torch.learning.trainer import Trainer, TrainerSettings, evaluate_instances
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.lexicon import induce_lexicon

#: shape (round, square) and "something rests on it", the cue a landmark cube always has in the training scenes
BLOCKS = {"hog": slice(0, 2), "color": slice(2, 3)}


def _scene(objects: list[tuple[str, bool]], on: tuple[int, int] | None, rng: np.random.Generator) -> SceneFeatures:
    n = len(objects)
    cat = rng.normal(size=(n, 3)) * 0.3
    for e, (shape, carries) in enumerate(objects):
        cat[e, ("ball", "cube").index(shape)] += 0.4
        cat[e, 2] += 2.0 * carries
    rel = rng.normal(size=(n, n, 2)) * 0.1
    if on is not None:
        rel[on[0], on[1], 0] += 1.0
    return toy_features(cat, rel, BLOCKS)



def _train(kind: ObjectKindSettings) -> tuple[LSPModel, dict[str, SceneFeatures], list[Instance]]:
    """People point at a ball resting on a cube and name the cube only as its landmark."""
    rng = np.random.default_rng(0)
    scenes, instances = {}, []
    for k in range(24):
        sid = str(k)
        scenes[sid] = _scene([("ball", False), ("cube", True)], (0, 1), rng)
        instances.append(pointed(sid, "the ball on the cube", 0, 2))
    lex = induce_lexicon([i.text for i in instances], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 3, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    settings = TrainerSettings(epochs=8, lr=0.3, l2=1e-3, progress=False, eval_every=0, object_kind=kind)
    Trainer(model, settings).fit(instances, scenes)
    return model, scenes, instances


def _bare_cubes_named(model: LSPModel) -> float:
    """Share of held-out bare cubes (nothing on them) that "cube" is true of."""
    rng = np.random.default_rng(1)
    hits = []
    for _ in range(10):
        with torch.no_grad():
            cat, _ = model.scene_scores(_scene([("ball", False), ("cube", False)], None, rng))
        hits.append(float(cat[model.grounding.cat_index["cube"], 1]) > 0)
    return float(np.mean(hits))


def test_a_landmark_noun_names_objects_nobody_pointed_at() -> None:
    model, scenes, instances = _train(ObjectKindSettings(weight=1.0))
    assert evaluate_instances(model, instances, scenes)["accuracy"] == 1.0
    assert _bare_cubes_named(model) >= 0.9
    paper, _, _ = _train(ObjectKindSettings())
    assert _bare_cubes_named(paper) <= 0.5


def test_the_prior_pushes_only_each_segments_best_noun() -> None:
    index = {"ball": 0, "cube": 1, "small": 2}
    prior = ObjectKindPrior({"ball", "cube", "table"}, index, ObjectKindSettings(weight=2.0, margin=1.0))
    assert prior.nouns == ["ball", "cube"]  # a noun with no classifier is left out
    scores = torch.tensor([[0.2, -1.0, 3.0], [-0.5, 0.4, 0.0], [5.0, 5.0, -2.0]], requires_grad=True)
    loss = prior(scores)
    assert torch.isclose(loss, torch.tensor(2.0 * (0.8 + 0.6 + 0.0) / 3))
    loss.backward()
    grad = scores.grad
    assert grad[0, 0] < 0 and grad[1, 1] < 0  # the best noun of segments 0 and 1 is pushed up
    assert grad[1, 0] == 0 and grad[0, 1] == 0 and grad[2].abs().sum() == 0  # not the others, not "small"
    assert grad[:, 2].abs().sum() == 0  # segment 2 has a noun above the margin


def _teach(tmp_path: Path, **priors: object) -> LSPModel:
    """The same examples taught online, one at a time, to a model that knows no words."""
    rng = np.random.default_rng(0)
    scenes = {str(k): _scene([("ball", False), ("cube", True)], (0, 1), rng) for k in range(24)}
    model = empty_model(ModelSettings(determiners="lsp_det"), FeatureNormalizer.fit(scenes.values()), 3, 2)
    learner = OnlineLearner(model, OnlineSettings(l2=1e-3, **priors), GenerationSettings(),  # type: ignore[arg-type]
                            scenes.__getitem__, tmp_path / "online.pt")  # fmt: skip
    for k in range(24):
        learner.learn(Taught(k + 1, "the ball on the cube", str(k), 0, 2))
    assert not learner.errors and learner.learned == 24
    return learner.model


def test_the_online_learner_keeps_the_priors_it_is_configured_with(tmp_path: Path) -> None:
    paper = _teach(tmp_path)
    assert _bare_cubes_named(_teach(tmp_path, object_kind=ObjectKindSettings(weight=1.0))) >= 0.9
    assert _bare_cubes_named(paper) <= 0.5
    held = _teach(tmp_path, shape_bias=ShapeBiasSettings(ignore=("color",)))

    def carries(model: LSPModel) -> float:  # the noun's weight on the "something rests on it" cue
        return float(model.grounding.cat_weight.detach()[model.grounding.cat_index["cube"], 2])

    assert carries(held) == 0.0 and carries(paper) != 0.0
