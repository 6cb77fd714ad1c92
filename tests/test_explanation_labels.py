"""Explanation labels: the instances a gold explanation relies on and the pairs a "the" rules out, as labels."""

import numpy as np
import pytest
import torch

from lsp_torch.inference.ilp import ProblemKind
from lsp_torch.learning.explanation_labels import ExplanationLabels, ExplanationLabelSettings
from lsp_torch.learning.model import InferenceStats, LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import Trainer, TrainerSettings
from lsp_torch.semantics.lexicon import induce_lexicon
from tests.test_exclusivity import _instances, _landmark_world
from tests.test_learning import COLOURS, _scene

ON = ExplanationLabelSettings(relations=1.0, margin=1.0, unlabelled=0.3)


def _learner(scenes, said):  # type: ignore[no-untyped-def]
    """The instances of (text, scene, pointed-at segment) triples and an untrained LSP+det model for them."""
    insts = _instances(said)
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    return insts, model


def _world(n: int = 8, seed: int = 0, far: str = "ball"):  # type: ignore[no-untyped-def]
    """A ball beside a cube and a second object farther off; people point at the near ball. With a far ball "the
    ball beside the cube" rules it out; with a far cube "the red ball beside the blue cube" rules nothing out (the
    colours alone pick both), as GRE3D3's "the ball in front of the cube" in a one-ball scene."""
    rng = np.random.default_rng(seed)
    scenes, said = {}, []
    for k in range(n):
        c = rng.permutation(COLOURS)
        sid = str(k)
        objects = [(str(c[0]), "ball"), (str(c[1]), "cube"), (str(c[2]), far)]
        x_far = 1.0 + float(rng.uniform(1.5, 2.5))
        scenes[sid] = _scene(objects, rng, [0.0, 1.0, x_far])  # relation features: minus the distance
        if far == "ball":
            said += [(f"the {c[0]} ball", sid, 0), (f"the ball beside the {c[1]} cube", sid, 0),
                     ("the ball beside the cube", sid, 0), (f"the {c[1]} cube", sid, 1)]  # fmt: skip
        else:
            said += [(f"the {c[0]} ball beside the {c[1]} cube", sid, 0), (f"the {c[0]} ball", sid, 0),
                     (f"the {c[1]} cube", sid, 1), (f"the {c[2]} cube", sid, 2)]  # fmt: skip
    return scenes, *_learner(scenes, said)


def test_the_pairs_a_the_rules_out_are_the_other_ball_and_the_cube():
    scenes, insts, model = _world()
    inst = next(i for i in insts if i.text == "the ball beside the cube")
    cat, rel = model.numpy_scores(scenes[inst.scene_id])
    cands = model.candidates(inst.tokens, 10)
    ps = model.parse_scorer([c.parse.features for c in cands]).detach().numpy()
    gold = model.decide(cands, ps, cat.astype(np.float64), rel.astype(np.float64), ProblemKind.GOLD, inst.gold,
                        InferenceStats())  # fmt: skip
    assert gold is not None and "beside-rel" in gold.rel_slots
    balls = gold.solution.categories(gold.structure)[gold.cat_slots.index("ball")]
    labels = ExplanationLabels.of(gold)
    # the pointed-at ball is beside the cube; segment 2, if the explanation calls it a ball, is beside no cube
    assert labels.categories == [("ball", 0), ("cube", 1)] and labels.landmark_categories == [("cube", 1)]
    assert labels.positives == [("beside-rel", 0, 1)]
    assert labels.negatives == ([("beside-rel", 2, 1)] if balls[2] > 0.5 else [])


def _beside(labels: ExplanationLabelSettings) -> tuple[np.ndarray, np.ndarray]:
    """The learned "beside" on (pointed-at ball, cube) and on (far ball, cube), scene by scene."""
    scenes, insts, model = _world()
    settings = TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0, explanation_labels=labels)
    Trainer(model, settings).fit(insts, scenes)
    r = model.grounding.rel_index["beside-rel"]
    near, far = [], []
    with torch.no_grad():
        for sid in sorted(scenes):
            _, rel = model.scene_scores(scenes[sid])
            near.append(float(rel[r, 0, 1]))
            far.append(float(rel[r, 2, 1]))
    return np.array(near), np.array(far)


def test_beside_is_false_of_the_pairs_the_presupposition_rules_out():
    near, far = _beside(ON)
    assert (near > 0).all() and (far < 0).all()
    # the paper's learner: the structured hinge leaves "beside" true of a far ball (scene 4 here)
    near_off, far_off = _beside(ExplanationLabelSettings())
    assert (near_off > 0).all() and (far_off > 0).any()
    # pairs the explanation relies on kept above the margin, without the weak negatives: far balls go positive
    _, far_positives_only = _beside(ExplanationLabelSettings(relations=1.0, margin=1.0, unlabelled=0.0))
    assert (far_positives_only > 0).sum() > (far_off > 0).sum()


def _cube_scores(labels: ExplanationLabelSettings) -> tuple[np.ndarray, np.ndarray]:
    """The learned "cube" on the pointed-at balls and on the landmark cubes (``cube`` is said of landmarks only)."""
    scores = _cube_everywhere(labels)
    return scores[:, 0], scores[:, 1]


def _cube_everywhere(labels: ExplanationLabelSettings) -> np.ndarray:
    """The learned "cube" ``[scene, object]``: object 0 the pointed-at ball, 1 the landmark cube, 2 the other ball."""
    scenes, insts = _landmark_world()
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    settings = TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0, explanation_labels=labels)
    Trainer(model, settings).fit(insts, scenes)
    cube = model.grounding.cat_index["cube"]
    with torch.no_grad():
        return np.array([model.scene_scores(scenes[sid])[0][cube].numpy() for sid in sorted(scenes)])


@pytest.mark.parametrize("referent_words", [True, False])
def test_a_noun_said_only_of_landmarks_is_true_of_the_landmarks_and_false_of_the_targets(referent_words: bool):
    labels = ExplanationLabelSettings(categories=1.0, margin=1.0, unlabelled=0.1, referent_words=referent_words)
    targets, landmarks = _cube_scores(labels)
    assert (landmarks > 0).all() and (targets < 0).all()
    # the paper's learner ranks the landmarks first too, but leaves some of them within the margin of false
    targets_off, landmarks_off = _cube_scores(ExplanationLabelSettings())
    assert (targets_off < 0).all() and not (landmarks_off > labels.margin).all()
    assert (landmarks > landmarks_off + 0.1).all()


def test_the_labels_wait_for_their_warmup_epochs():
    """Warm-up epochs train as the paper's learner does; the labels act from the first epoch after them."""
    targets_off, landmarks_off = _cube_scores(ExplanationLabelSettings())
    on = {"categories": 1.0, "margin": 1.0, "unlabelled": 0.1, "referent_words": False}
    targets_warm, landmarks_warm = _cube_scores(ExplanationLabelSettings(**on, warmup=10))  # all 10 epochs without
    np.testing.assert_allclose(landmarks_warm, landmarks_off, rtol=0, atol=1e-6)
    np.testing.assert_allclose(targets_warm, targets_off, rtol=0, atol=1e-6)
    _, landmarks_late = _cube_scores(ExplanationLabelSettings(**on, warmup=5))
    assert (landmarks_late > landmarks_off + 1e-3).all()


def _gold(reading: str, words: int, graph: str):  # type: ignore[no-untyped-def]
    """The gold explanation of the first description of ``words`` words, among the parses whose graph holds
    ``graph`` (the one the test is about, whatever an untrained parse scorer prefers)."""
    scenes, insts = _landmark_world()
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2,
                     ModelSettings(determiners="lsp_det", reading=reading), "lp", seed=0, init_scale=0.1)  # fmt: skip
    inst = next(i for i in insts if len(i.text.split()) == words)
    cat, rel = model.numpy_scores(scenes[inst.scene_id])
    cands = [c for c in model.candidates(inst.tokens, 10) if graph in str(c.graph)]
    ps = model.parse_scorer([c.parse.features for c in cands]).detach().numpy()
    gold = model.decide(cands, ps, cat.astype(np.float64), rel.astype(np.float64), ProblemKind.GOLD, inst.gold,
                        InferenceStats())  # fmt: skip
    assert gold is not None
    return gold, inst.text.split()


def test_the_literal_the_rules_out_its_phrase_on_every_other_object():
    # "the ball left of the red cube": one red cube, so each other object is not red or not a cube
    gold, text = _gold("literal", 7, "y = ∧1,2 [the]\n4: x = ∃ left-rel · 3")
    kb = gold.solution.categories(gold.structure)
    (landmark,) = np.flatnonzero((kb[gold.cat_slots.index("cube")] > 0.5) & (kb[gold.cat_slots.index(text[5])] > 0.5))
    words = tuple(sorted(("cube", text[5])))
    # the referent's phrase holds a relation: it labels nothing
    assert ExplanationLabels.of(gold).presupposed == [(words, e, True) for e in range(3) if e != landmark]
    # under the relational reading "the red cube" counts landmarks per ball and says nothing of the others
    relational, _ = _gold("relational", 7, "y = ∧1,2 [the]\n4: x = ∃ left-rel · 3")
    assert ExplanationLabels.of(relational).presupposed == []
    # "the red ball": the referent's own phrase, not a landmark's
    phrase, text = _gold("literal", 3, "∧0,1 [the]  (root)")
    assert ExplanationLabels.of(phrase).presupposed == [
        (tuple(sorted(("ball", text[1]))), e, False) for e in (1, 2)]  # fmt: skip


def test_the_objects_a_the_rules_out_are_taught_no_cube():
    """``cube`` is said only in "the cube" (a landmark's phrase): the structured hinge leaves it within the margin
    of false on some balls; the presupposed negatives put every ball below it, in every scene."""
    on = _cube_everywhere(ExplanationLabelSettings(presupposed=1.0, margin=1.0))
    off = _cube_everywhere(ExplanationLabelSettings())
    assert (on[:, [0, 2]] < -1.0).all() and not (off[:, [0, 2]] < -1.0).all()
    assert (on[:, 1] > 0).all()


def _beside_unruled(labels: ExplanationLabelSettings) -> tuple[np.ndarray, np.ndarray]:
    """The learned "beside" on (ball, the cube beside it) and on (ball, the far cube), scene by scene."""
    scenes, insts, model = _world(far="cube")
    settings = TrainerSettings(epochs=10, lr=0.3, l2=1e-3, progress=False, eval_every=0, explanation_labels=labels)
    Trainer(model, settings).fit(insts, scenes)
    r = model.grounding.rel_index["beside-rel"]
    with torch.no_grad():
        rels = [model.scene_scores(scenes[sid])[1][r] for sid in sorted(scenes)]
    return np.array([float(x[0, 1]) for x in rels]), np.array([float(x[0, 2]) for x in rels])


def test_a_relation_is_taught_where_its_instance_rules_nothing_out_only_when_asked():
    near_on, far_on = _beside_unruled(ExplanationLabelSettings(relations=1.0, relations_unruled=True))
    assert (near_on > 0).all() and (far_on < 0).all()
    # labels only where something is ruled out: this "beside" is never labelled, and the structured hinge, for
    # which the colours decide, leaves it where it started
    near_off, far_off = _beside_unruled(ExplanationLabelSettings(relations=1.0))
    assert (near_off - far_off).mean() < 0.5 * (near_on - far_on).mean()
