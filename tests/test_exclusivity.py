"""Mutual exclusivity: which words compete, from the training utterances alone, and what the prior teaches."""

import numpy as np
import pytest
import torch

from lsp_torch.learning.data import Instance
from lsp_torch.learning.exclusivity import (
    ExclusivityPrior,
    ExclusivitySettings,
    RelationExclusivityPrior,
    exclusive_pairs,
    exclusive_relation_pairs,
)
from lsp_torch.learning.model import LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import Trainer, TrainerSettings
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.lexicon import induce_lexicon
from lsp_torch.semantics.tokens import tokenize
from tests.test_learning import COLOURS, _scene

OFF = ExclusivitySettings()
ON = ExclusivitySettings(weight=1.0, margin=1.0, min_count=3, tolerance=0.05, function_share=0.2)


def _instances(said: list[tuple[str, str, int]]) -> list[Instance]:
    """(text, scene, pointed-at segment) -> instances on three-segment scenes."""
    out = []
    for k, (text, sid, seg) in enumerate(said):
        gold = np.zeros(3, dtype=bool)
        gold[seg] = True
        out.append(Instance(text, tokenize(text), sid, gold, seg, 1, False, (k,)))
    return out


def _pairs(said: list[tuple[str, str, int]]) -> list[tuple[str, str]]:
    insts = _instances(said)
    return exclusive_pairs(insts, induce_lexicon([i.text for i in insts], "lsp_det"), ON)


def test_object_words_never_said_of_one_object_are_exclusive():
    said = [(f"the small {c} ball on top of the {d} cube", str(k), 0)
            for k, (c, d) in enumerate([("red", "blue"), ("green", "red"), ("blue", "green"), ("red", "green"),
                                           ("blue", "red"), ("green", "blue")])]
    pairs = _pairs(said)
    assert ("ball", "cube") in pairs  # "cube" is said only of landmarks, never of a ball
    assert ("blue", "green") in pairs and ("green", "red") in pairs  # colours: one dimension, both with "small"
    assert not any("small" in p for p in pairs)  # said with every colour: another dimension
    assert not any("top" in p for p in pairs)  # the noun of "on top of" names no kind of object


def test_words_two_people_say_of_one_object_are_compatible():
    said = [("the red ball on top of the blue cube", "a", 0), ("the red sphere on top of the blue cube", "a", 0),
            ("the green ball on top of the red cube", "b", 0), ("the green sphere on top of the red cube", "b", 0),
            ("the blue ball on top of the green cube", "c", 0),
            ("the blue sphere on top of the green cube", "c", 0)]  # fmt: skip
    pairs = _pairs(said)
    assert ("ball", "sphere") not in pairs
    assert ("ball", "cube") in pairs and ("cube", "sphere") in pairs


def test_prior_pushes_down_the_weaker_of_two_exclusive_words_only():
    prior = ExclusivityPrior([("ball", "cube")], {"ball": 0, "cube": 1, "red": 2}, ON)
    scores = torch.tensor([[3.0, -2.0], [0.5, 1.0], [5.0, 5.0]], requires_grad=True)  # [C, E]: ball, cube, red
    loss = prior(scores)
    loss.backward()
    # segment 0 (a ball the classifiers trust): min(3, 0.5) + 1 > 0, the push is on "cube"; segment 1: min < -1
    assert float(loss.detach()) == pytest.approx(1.5 / 2)
    assert scores.grad[1, 0] > 0 and scores.grad[0, 0] == 0 and scores.grad[:, 1].abs().sum() == 0
    assert scores.grad[2].abs().sum() == 0  # "red" is in no pair
    off = ExclusivityPrior([("ball", "cube")], {"ball": 0, "cube": 1}, ExclusivitySettings())
    assert float(off(scores)) == 0.0


def _landmark_world(seed: int = 0) -> tuple[dict, list[Instance]]:
    """Scenes of a ball on a cube beside another ball: people point at the ball on the cube, and "cube" is said
    only of the landmark."""
    rng = np.random.default_rng(seed)
    scenes, said = {}, []
    for k in range(8):
        c = rng.permutation(COLOURS)
        objs = [(str(c[0]), "ball"), (str(c[1]), "cube"), (str(c[2]), "ball")]
        sid = str(k)
        scenes[sid] = _scene(objs, rng)
        said += [(f"the {c[0]} ball", sid, 0), (f"the ball left of the {c[1]} cube", sid, 0),
                 (f"the {c[0]} ball left of the cube", sid, 0)]  # fmt: skip
    return scenes, _instances(said)


def _cube_scores(exclusivity: ExclusivitySettings = OFF, knowledge_loss: float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The learned "cube" classifier's scores on the targets (balls) and on the landmarks (cubes)."""
    scenes, insts = _landmark_world()
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    settings = TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0, exclusivity=exclusivity,
                               knowledge_loss=knowledge_loss)  # fmt: skip
    Trainer(model, settings).fit(insts, scenes)
    cube = model.grounding.cat_index["cube"]
    with torch.no_grad():
        on_targets, on_landmarks = [], []
        for sid in sorted(scenes):
            cat, _ = model.scene_scores(scenes[sid])
            on_targets.append(float(cat[cube, 0]))
            on_landmarks.append(float(cat[cube, 1]))
    return np.array(on_targets), np.array(on_landmarks)


def test_cube_said_only_of_landmarks_is_false_of_the_targets():
    targets, landmarks = _cube_scores(ON)
    assert (targets < -ON.margin).all() and (landmarks > 0).all()
    # without the prior the presuppositions alone make "cube" false of the balls here, but by less than the margin
    targets_off, landmarks_off = _cube_scores(ExclusivitySettings())
    assert (targets_off < 0).all() and not (targets_off < -ON.margin).all()


def test_the_prior_waits_for_its_warmup_epochs():
    """Warm-up epochs train as the paper's learner does; the prior acts from the first epoch after them."""
    targets_off, _ = _cube_scores(OFF)
    warm = ExclusivitySettings(weight=1.0, margin=1.0, min_count=3, tolerance=0.05, function_share=0.2, warmup=10)
    targets_warm, _ = _cube_scores(warm)
    np.testing.assert_allclose(targets_warm, targets_off, rtol=0, atol=1e-6)  # all 10 epochs without it
    late = ExclusivitySettings(weight=1.0, margin=1.0, min_count=3, tolerance=0.05, function_share=0.2, warmup=5)
    targets_late, landmarks_late = _cube_scores(late)
    assert (targets_late < targets_off - 1e-3).all() and (landmarks_late > 0).all()


def _relation_pairs(said: list[tuple[str, str, int]]) -> list[tuple[str, str]]:
    insts = _instances(said)
    return exclusive_relation_pairs(insts, induce_lexicon([i.text for i in insts], "lsp_det"), ON)


def test_relation_words_never_said_of_one_pair_are_exclusive():
    on_top = [(f"the {c} ball on top of the cube", s, 0) for c, s in [("red", "a"), ("blue", "b"), ("green", "c")]]
    in_front = [(f"the {c} ball in front of the cube", s, 0) for c, s in [("red", "d"), ("blue", "e"), ("green", "f")]]
    pairs = _relation_pairs(on_top + in_front)
    assert ("front-rel", "top-rel") in pairs and ("in-rel", "on-rel") in pairs
    assert not any("of-rel" in p for p in pairs)  # said with both
    assert not any(r in p for p in pairs for r in ("ball-rel", "cube-rel", "red-rel"))  # words of the phrases
    # one person says "in front of" of a pair three others call "on top of": the two are compatible
    both = [*on_top, ("the red ball in front of the cube", "a", 0), *in_front]
    assert ("front-rel", "top-rel") not in _relation_pairs(both)


def test_relation_prior_pushes_down_the_weaker_relation_of_each_pair_of_distinct_segments():
    prior = RelationExclusivityPrior([("front-rel", "top-rel")], {"front-rel": 0, "top-rel": 1, "of-rel": 2},
                                     ExclusivitySettings(relations=2.0, margin=1.0))  # fmt: skip
    scores = torch.zeros(3, 2, 2)
    scores[0] = torch.tensor([[9.0, 2.0], [-3.0, 9.0]])  # front: diagonal entries are no pair
    scores[1] = torch.tensor([[9.0, 0.5], [1.0, 9.0]])
    scores[2] = 5.0
    scores.requires_grad_(True)
    loss = prior(scores)
    loss.backward()
    # pair (0, 1): min(2, 0.5) + 1 = 1.5, on "top"; pair (1, 0): min(-3, 1) + 1 < 0; mean over the 2 pairs, times 2
    assert float(loss.detach()) == pytest.approx(2.0 * 1.5 / 2)
    assert scores.grad[1, 0, 1] > 0 and scores.grad[0, 0, 1] == 0 and scores.grad[:, 1, 0].abs().sum() == 0
    assert scores.grad[:, [0, 1], [0, 1]].abs().sum() == 0 and scores.grad[2].abs().sum() == 0
    assert float(RelationExclusivityPrior([("front-rel", "top-rel")], {"front-rel": 0, "top-rel": 1},
                                          ON)(scores)) == 0.0  # ON's relation weight is 0  # fmt: skip


def _on_and_front_world() -> tuple[dict[str, SceneFeatures], list[Instance]]:
    """Scenes of a ball on a cube or in front of it, beside a second ball: "on top of" is said only of the first
    kind and "in front of" only of the second, so nothing ever says that a ball in front of a cube is not on it."""
    rng = np.random.default_rng(0)
    scenes, said = {}, []
    for k in range(12):
        front = k % 2 == 1
        objs = [(str(c), shape) for c, shape in zip(rng.permutation(COLOURS), ("ball", "cube", "ball"), strict=True)]
        f = _scene(objs, rng)
        rel = torch.zeros(3, 3, 2)
        rel[0, 1, int(front)] = 1.0  # the pointed-at ball's pair with the cube: dimension 0 "on", 1 "in front"
        rel += 0.05 * torch.randn(3, 3, 2, generator=torch.Generator().manual_seed(k))
        rel[[0, 1, 2], [0, 1, 2]] = 0.0
        scenes[str(k)] = SceneFeatures(f.cat, rel, f.boxes, f.image_size, f.cat_blocks)
        said += [(f"the ball {'in front' if front else 'on top'} of the cube", str(k), 0)] * 2
    return scenes, _instances(said)


def _top_on_front_pairs(relations: float) -> np.ndarray:
    """The learned "top" relation's scores on the pairs of a ball in front of a cube."""
    scenes, insts = _on_and_front_world()
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    exclusivity = ExclusivitySettings(relations=relations, margin=1.0, min_count=3)
    settings = TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0, exclusivity=exclusivity)
    Trainer(model, settings).fit(insts, scenes)
    top = model.grounding.rel_index["top-rel"]
    with torch.no_grad():
        return np.array([float(model.scene_scores(scenes[s])[1][top, 0, 1]) for s in sorted(scenes) if int(s) % 2])


def test_on_top_of_learns_to_be_false_of_a_ball_in_front_of_a_cube():
    with_prior, without = _top_on_front_pairs(1.0), _top_on_front_pairs(0.0)
    assert (with_prior < -0.5).all()  # in front of the cube, so not on top of it
    assert (without > 0).sum() >= len(without) // 2  # without the prior nothing says so


def _colour_scores(experiment: str, root, tmp_path) -> dict[str, tuple[list[float], list[float]]]:  # type: ignore[no-untyped-def]
    """GRE3D3 development fold 0 (seed 0) trained under ``experiment``: each colour word's scores on the fold's
    held-out objects of its colour and of the others."""
    from hydra import compose, initialize_config_dir

    from lsp_torch.config import PROJECT_ROOT
    from lsp_torch.experiment import prepare, train

    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[f"experiment={experiment}", "data=gre3d3", f"data.root={root}",
                                          "dev_folds=4", "fold_subset=[0]", "n_jobs=1", "logger=none", "seed=0",
                                          f"paths.cache_dir={tmp_path / 'cache'}"])  # fmt: skip
    train(cfg, tmp_path / experiment)
    corpus, perceived, folds = prepare(cfg)
    blob = torch.load(tmp_path / experiment / "fold0" / "model.pt", weights_only=False)
    model = LSPModel.from_state_dict(blob["model"], "lp")
    out: dict[str, tuple[list[float], list[float]]] = {c: ([], []) for c in ("blue", "green", "red", "yellow")}
    for sid in sorted({corpus.examples[i].scene_id for i in folds[0].test}):
        with torch.no_grad():
            cat, _ = model.scene_scores(perceived[sid].features)
        for o in corpus.scenes[sid].objects:
            for c, (own, other) in out.items():
                s = float(cat[model.grounding.cat_index[c], perceived[sid].object_segment[o.id]])
                (own if o.color == c else other).append(s)
    return out


@pytest.mark.slow
def test_colour_words_learn_their_colour_only_under_the_prior(gre3d3_root, tmp_path):
    """On GRE3D3 the hinge lets size and shape carry a colour word ("red" scores the blue objects of fold 0 above
    the red ones); with the colours competing on every training segment each is positive on its colour and
    negative on the others' held-out objects."""
    for c, (own, other) in _colour_scores("exclusive_words", gre3d3_root, tmp_path).items():
        assert min(own) > 0 > max(other), c
    plain = _colour_scores("object_nouns", gre3d3_root, tmp_path)
    assert any(min(own) < max(other) for own, other in plain.values())
