"""The shape bias: object nouns learned from small pointed-at objects still name a large one, because their
weights on the size and place features are held at zero; adjectives keep reading size. Its counterpart for
adjectives: a colour word learned from balls names a cube of its colour, its weights on shape held at zero."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from toy_scenes import pointed, toy_features

from lsp_torch.errors import ConfigError
from lsp_torch.learning.data import Instance
from lsp_torch.learning.exclusivity import ExclusivitySettings, object_modifiers
from lsp_torch.learning.model import LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.shape_bias import ShapeBiasSettings, noun_feature_mask
from lsp_torch.learning.trainer import Trainer, TrainerSettings, evaluate_instances
from lsp_torch.perception.features import GEOMETRY_NAMES, SceneFeatures
from lsp_torch.semantics.lexicon import induce_lexicon

SIZE = ("area", "width", "height", "area_vs_largest", "height_vs_tallest", "width_vs_widest")
BLOCKS = {"hog": slice(0, 2), "color": slice(2, 4), "geometry": slice(4, 4 + len(GEOMETRY_NAMES))}


def _scene(objects: list[tuple[str, str]], rng: np.random.Generator) -> SceneFeatures:
    """Segments with a noisy shape one-hot (round, square) and size features (0 small, 1 large)."""
    n = len(objects)
    cat = rng.normal(size=(n, BLOCKS["geometry"].stop)) * 0.1
    cat[:, :2] = rng.normal(size=(n, 2)) * 0.3
    for e, (shape, size) in enumerate(objects):
        cat[e, ("ball", "cube").index(shape)] += 0.5
        for name in SIZE:
            cat[e, BLOCKS["geometry"].start + GEOMETRY_NAMES.index(name)] += float(size == "large")
    rel = rng.normal(size=(n, n, 2)) * 0.1
    return toy_features(cat, rel, BLOCKS)



def _world(seed: int = 0) -> tuple[dict[str, SceneFeatures], list[Instance]]:
    """People point at small balls only: a small ball, a small cube and a large ball or cube; "the small ball"
    where the large one is a ball too, else "the ball" (two in three scenes)."""
    rng = np.random.default_rng(seed)
    scenes, instances = {}, []
    for k in range(24):
        shape, other = "ball", "cube"
        large = (other, other, shape)[k % 3]
        objects = [(shape, "small"), (other, "small"), (large, "large")]
        sid = str(k)
        scenes[sid] = _scene(objects, rng)
        text = f"the small {shape}" if large == shape else f"the {shape}"
        instances.append(pointed(sid, text, 0, 3))
    return scenes, instances


def _train(shape_bias: ShapeBiasSettings) -> tuple[LSPModel, dict[str, SceneFeatures], list[Instance]]:
    scenes, instances = _world()
    lex = induce_lexicon([i.text for i in instances], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), BLOCKS["geometry"].stop, 2,
                     ModelSettings(determiners="lsp_det"), "lp", seed=0, init_scale=0.1)  # fmt: skip
    settings = TrainerSettings(epochs=8, lr=0.3, l2=1e-3, progress=False, eval_every=0, shape_bias=shape_bias)
    Trainer(model, settings).fit(instances, scenes)
    return model, scenes, instances


def _large_ball_found(model: LSPModel) -> float:
    """Accuracy of "the ball" on ten held-out scenes of one large ball between two small cubes."""
    rng = np.random.default_rng(1)
    test = {str(i): _scene([("cube", "small"), ("ball", "large"), ("cube", "small")], rng) for i in range(10)}
    return evaluate_instances(model, [pointed(sid, "the ball", 1, 3) for sid in test], test)["accuracy"]


def test_a_noun_learned_from_small_objects_names_the_large_one() -> None:
    model, scenes, instances = _train(ShapeBiasSettings(ignore=SIZE))
    w = model.grounding.cat_weight.detach()
    sizes = [BLOCKS["geometry"].start + GEOMETRY_NAMES.index(n) for n in SIZE]
    assert torch.all(w[model.grounding.cat_index["ball"], sizes] == 0.0)
    assert torch.any(w[model.grounding.cat_index["small"], sizes] != 0.0)  # adjectives still read size
    assert evaluate_instances(model, instances, scenes)["accuracy"] == 1.0
    assert _large_ball_found(model) >= 0.8
    paper, _, _ = _train(ShapeBiasSettings())  # the paper's learner: "ball" means small and round here
    assert _large_ball_found(paper) <= 0.5


def test_only_object_nouns_and_the_named_features_are_held() -> None:
    model, _, _ = _train(ShapeBiasSettings())
    mask = noun_feature_mask(model.grounding, {"ball"}, BLOCKS, ShapeBiasSettings(ignore=("area", "color")))
    ball = model.grounding.cat_index["ball"]
    assert mask.sum() == 3 and mask[ball, BLOCKS["geometry"].start] and mask[ball, 2] and mask[ball, 3]
    with pytest.raises(ConfigError, match="'size' is neither a category feature block"):
        noun_feature_mask(model.grounding, {"ball"}, BLOCKS, ShapeBiasSettings(ignore=("size",)))


def _colour_world(seed: int = 0) -> tuple[dict[str, SceneFeatures], list[Instance]]:
    """People point at balls only: a red or blue ball beside a ball of the other colour and a cube of its own,
    described "the red ball" / "the blue ball" (shape in the first block, colour one-hot in the second)."""
    rng = np.random.default_rng(seed)
    scenes, instances = {}, []
    for k in range(24):
        colour = ("red", "blue")[k % 2]
        n = 3
        cat = rng.normal(size=(n, BLOCKS["geometry"].stop)) * 0.1
        for e, (shape, c) in enumerate([("ball", colour), ("ball", "blue" if colour == "red" else "red"),
                                        ("cube", colour)]):  # fmt: skip
            cat[e, ("ball", "cube").index(shape)] += 1.0
            cat[e, 2 + ("red", "blue").index(c)] += 1.0
        scenes[str(k)] = toy_features(cat, rng.normal(size=(n, n, 2)) * 0.1, BLOCKS)
        instances.append(pointed(str(k), f"the {colour} ball", 0, n))
    return scenes, instances


def _red_on_cubes(shape_bias: ShapeBiasSettings) -> tuple[LSPModel, float]:
    """The learned model and its "red" on a red cube (held out: shape one-hot cube, colour red)."""
    scenes, instances = _colour_world()
    lex = induce_lexicon([i.text for i in instances], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), BLOCKS["geometry"].stop, 2,
                     ModelSettings(determiners="lsp_det"), "lp", seed=0, init_scale=0.1)  # fmt: skip
    settings = TrainerSettings(epochs=8, lr=0.3, l2=1e-3, progress=False, eval_every=0, shape_bias=shape_bias,
                               exclusivity=ExclusivitySettings(min_count=2))  # fmt: skip
    Trainer(model, settings).fit(instances, scenes)
    cube = np.zeros((1, BLOCKS["geometry"].stop))
    cube[0, 1], cube[0, 2] = 1.0, 1.0
    with torch.no_grad():
        cat, _ = model.scene_scores(toy_features(cube, np.zeros((1, 1, 2)), BLOCKS))
    return model, float(cat[model.grounding.cat_index["red"], 0])


def test_an_adjective_learned_from_balls_names_a_cube_of_its_colour() -> None:
    model, red_with = _red_on_cubes(ShapeBiasSettings(adjectives=("hog",)))
    w = model.grounding.cat_weight.detach()
    assert torch.all(w[model.grounding.cat_index["red"], BLOCKS["hog"]] == 0.0)
    assert torch.any(w[model.grounding.cat_index["ball"], BLOCKS["hog"]] != 0.0)  # nouns still read shape
    assert red_with > 0.5
    _, red_without = _red_on_cubes(ShapeBiasSettings())
    assert red_with > red_without  # without it "red" also reads the shape of the balls it was said of


def test_the_words_that_modify_object_nouns_are_the_adjectives_not_the_nouns() -> None:
    _, instances = _colour_world()
    lex = induce_lexicon([i.text for i in instances], "lsp_det")
    settings = ExclusivitySettings(min_count=2)
    assert object_modifiers(instances, lex, settings) == {"blue", "red"}
    assert object_modifiers(instances, lex, ExclusivitySettings(min_count=13)) == set()  # said 12 times each
