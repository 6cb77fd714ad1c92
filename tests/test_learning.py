"""Learning on a tiny synthetic world: subgradients, learnability, presupposition fallbacks, resume."""

import numpy as np
import pytest
import torch

from lsp_torch.inference.ilp import ProblemKind
from lsp_torch.learning.data import Instance
from lsp_torch.learning.model import InferenceStats, LSPModel, ModelSettings, _free_value
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import Trainer, TrainerSettings, evaluate_instances, hinge_terms
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.lexicon import induce_lexicon
from lsp_torch.semantics.tokens import tokenize

COLOURS = ["red", "blue", "green"]
SHAPES = ["ball", "cube"]


def _scene(objects: list[tuple[str, str]], rng: np.random.Generator, x: list[float] | None = None) -> SceneFeatures:
    """Segments described by one-hot colour and shape features plus noise; relations from x positions (left of
    by default; with positions ``x``, minus the distance)."""
    E = len(objects)
    cat = np.zeros((E, 8))
    for e, (c, s) in enumerate(objects):
        cat[e, COLOURS.index(c)] = 1.0
        cat[e, 3 + SHAPES.index(s)] = 1.0
    cat[:, 5:] = rng.normal(size=(E, 3)) * 0.1
    xs = np.arange(E, dtype=float) if x is None else np.asarray(x, dtype=float)
    rel = np.zeros((E, E, 2))
    if x is None:
        rel[:, :, 0] = np.sign(xs[None, :] - xs[:, None])  # first left of second: +1
    else:
        rel[:, :, 0] = -np.abs(xs[None, :] - xs[:, None])
    rel[:, :, 1] = rng.normal(size=(E, E)) * 0.1
    rel[np.arange(E), np.arange(E)] = 0.0
    boxes = torch.tensor([[10.0 * v, 0, 10, 10] for v in xs])
    return SceneFeatures(torch.tensor(cat, dtype=torch.float32), torch.tensor(rel, dtype=torch.float32), boxes,
                         (100, 100), {"hog": slice(0, 3), "color": slice(3, 5), "geometry": slice(5, 8)})  # fmt: skip


def _world(n_scenes: int = 12, seed: int = 0) -> tuple[dict[str, SceneFeatures], list[Instance]]:
    rng = np.random.default_rng(seed)
    scenes, instances = {}, []
    for k in range(n_scenes):
        objs = [(str(rng.choice(COLOURS)), str(rng.choice(SHAPES))) for _ in range(3)]
        while len(set(objs)) < 3:
            objs = [(str(rng.choice(COLOURS)), str(rng.choice(SHAPES))) for _ in range(3)]
        sid = str(k)
        scenes[sid] = _scene(objs, rng)
        t = int(rng.integers(3))
        text = f"{objs[t][0]} {objs[t][1]}"
        gold = np.zeros(3, dtype=bool)
        gold[t] = True
        instances.append(Instance(text, tokenize(text), sid, gold, t, 1, False, (k,)))
    return scenes, instances


def _model(instances: list[Instance], scenes: dict[str, SceneFeatures], determiners: str = "lsp",
           **kw) -> LSPModel:  # fmt: skip
    lex = induce_lexicon([i.text for i in instances] + ["the red ball left of the blue cube"], determiners)
    norm = FeatureNormalizer.fit(scenes.values())
    return LSPModel(lex, norm, 8, 2, ModelSettings(determiners=determiners, **kw), "lp", seed=0, init_scale=0.1)


def test_subgradient_matches_finite_differences_of_the_hinge():
    scenes, instances = _world(3, seed=1)
    model = _model(instances, scenes)
    inst = instances[0]
    cands = model.candidates(inst.tokens, 4)

    def hinge() -> torch.Tensor:
        cat, rel = model.scene_scores(scenes[inst.scene_id])
        h = hinge_terms(model, inst, cands, cat, rel, InferenceStats())
        assert h is not None
        return h

    h = hinge()
    assert float(h.detach()) > 0
    h.backward()
    w = model.grounding.cat_weight
    grad = w.grad.clone()
    eps = 1e-3  # the hinge is piecewise linear: exact away from kinks, float32 round-off aside
    rng = np.random.default_rng(0)
    checked = 0
    with torch.no_grad():
        for _ in range(12):
            i, j = int(rng.integers(w.shape[0])), int(rng.integers(w.shape[1]))
            w[i, j] += eps
            up = float(hinge())
            w[i, j] -= 2 * eps
            down = float(hinge())
            w[i, j] += eps
            assert (up - down) / (2 * eps) == pytest.approx(float(grad[i, j]), abs=1e-3)
            checked += 1
    assert checked == 12 and grad.abs().sum() > 0


@pytest.mark.parametrize("determiners", ["lsp", "lsp_det"])
def test_tiny_learnable_problem_reaches_full_training_accuracy(determiners):
    scenes, instances = _world(12)
    model = _model(instances, scenes, determiners)
    before = evaluate_instances(model, instances, scenes)["accuracy"]
    Trainer(model, TrainerSettings(epochs=15, lr=0.3, l2=1e-3, progress=False, eval_every=0)).fit(instances, scenes)
    after = evaluate_instances(model, instances, scenes)["accuracy"]
    assert after == 1.0 and before < 1.0


def test_unsatisfiable_presupposition_is_relaxed_and_counted():
    scenes, instances = _world(3)
    model = _model(instances, scenes, "lsp_det")
    inst = instances[0]
    text = "the " + inst.text
    cands = model.candidates(tokenize(text), 4)
    assert any(c.graph.marked for c in cands)
    cat, rel = (t.detach().numpy().astype(float) for t in model.scene_scores(scenes[inst.scene_id]))
    two = np.array([True, True, False])  # "the red ball" cannot denote two segments
    stats = InferenceStats()
    ps = np.zeros(len(cands))
    d = model.decide(cands, ps, cat, rel, ProblemKind.GOLD, two, stats)
    assert d is not None and d.relaxed and stats.relaxed == 1 and stats.infeasible >= 1
    assert (d.solution.root(d.structure) == two).all()


def test_resume_equals_uninterrupted(tmp_path):
    scenes, instances = _world(8)
    settings = TrainerSettings(epochs=3, progress=False, eval_every=0)
    straight = _model(instances, scenes)
    Trainer(straight, settings).fit(instances, scenes)

    first = _model(instances, scenes)
    Trainer(first, TrainerSettings(epochs=2, progress=False, eval_every=0), checkpoint_dir=tmp_path).fit(
        instances, scenes
    )
    resumed = _model(instances, scenes)  # a fresh process would rebuild the model the same way
    trainer = Trainer(resumed, settings, checkpoint_dir=tmp_path)
    assert trainer.resume() and trainer.start_epoch == 2
    trainer.fit(instances, scenes)
    for a, b in zip(straight.parameters(), resumed.parameters(), strict=True):
        assert torch.allclose(a, b, atol=1e-6)
    assert len(trainer.history) == 3


def test_a_candidate_is_left_at_its_lp_bound_only_when_the_bound_cannot_win():
    """Candidate a's relaxation is fractional (its LP bound above its exact optimum); candidate b's parse score
    puts b's total above a's bound (a is never made exact), between a's optimum and bound (a must be solved to
    lose), or below a's optimum (a wins, and b's bound, its total, leaves b unsolved)."""
    scenes, instances = _world(3)
    model = _model(instances, scenes, "lsp_det")
    a = model.candidates(tokenize("the red ball left of the blue cube"), 1)[0]
    b = model.candidates(tokenize("the blue cube"), 1)[0]
    C, R, E = len(model.grounding.cat_index), len(model.grounding.rel_index), 8
    rng = np.random.default_rng(0)
    kind, checked = ProblemKind.LOSS, 0
    for _ in range(200):
        cat, rel = rng.normal(size=(C, E)), rng.normal(size=(R, E, E))
        gold = np.zeros(E, dtype=bool)
        gold[rng.integers(E)] = True
        values = []
        for cand in (a, b):
            s, cats, rels = model.structure(cand.graph, E, kind)
            cs, rs = model.slot_scores(cats, rels, cat, rel)
            r = model.solver.relax(s, cs, rs, gold)
            values.append((r.bound - _free_value(cs, rs), model.solver.complete(s, r).objective - _free_value(cs, rs)))
        (a_bound, a_exact), (_, b_exact) = values
        if a_bound - a_exact < 0.05:
            continue
        cases = ((a_bound + 0.01, b, 1), ((a_bound + a_exact) / 2, b, 0), (a_exact - 0.01, a, 1))
        for b_total, winner, pruned in cases:
            stats = InferenceStats()
            d = model.decide([a, b], np.array([0.0, b_total - b_exact]), cat, rel, kind, gold, stats)
            assert d is not None, b_total
            assert (d.candidate.parse is winner.parse, stats.pruned) == (True, pruned), (b_total, a_bound, a_exact)
            assert d.total == pytest.approx(b_total if winner is b else a_exact)
        checked += 1
    assert checked >= 3


def test_deciding_best_bound_first_gives_the_answer_of_solving_every_candidate():
    """Candidates left at their box or LP bound change nothing: the winner and its total are those of solving
    every candidate exactly (ties to the earlier one), for every problem kind; and some LPs are never solved."""
    scenes, instances = _world(3)
    model = _model(instances, scenes, "lsp_det")
    texts = ["the red ball left of the blue cube", "the blue cube", "the red ball", "a red ball", "blue cube",
             "the ball left of a cube", "red cube"]  # fmt: skip
    cands = [model.candidates(tokenize(t), 1)[0] for t in texts]
    C, R, E = len(model.grounding.cat_index), len(model.grounding.rel_index), 6
    rng = np.random.default_rng(1)
    unrelaxed = 0
    for trial in range(60):
        kind = (ProblemKind.LOSS, ProblemKind.GOLD, ProblemKind.PREDICT)[trial % 3]
        cat, rel = rng.normal(size=(C, E)), rng.normal(size=(R, E, E))
        gold = None if kind is ProblemKind.PREDICT else np.eye(E, dtype=bool)[rng.integers(E)]
        pscores = rng.normal(scale=(0.1, 1.0, 3.0)[trial % 3], size=len(cands))
        totals = []
        for cand, p in zip(cands, pscores, strict=True):
            s, cats, rels = model.structure(cand.graph, E, kind)
            cs, rs = model.slot_scores(cats, rels, cat, rel)
            sol = model.solver.solve(s, cs, rs, gold)
            totals.append(p + sol.objective - _free_value(cs, rs) if sol.feasible else -np.inf)
        stats = InferenceStats()
        d = model.decide(cands, pscores, cat, rel, kind, gold, stats)
        want = int(np.argmax(totals))
        assert d is not None and d.total == pytest.approx(totals[want], abs=1e-6), trial
        assert d.candidate.parse is cands[want].parse, (trial, totals)
        assert stats.solves + stats.pruned == len(cands)
        unrelaxed += stats.unrelaxed
    assert unrelaxed > 0


def test_dropping_compiled_structures_changes_nothing(monkeypatch):
    """Structures evicted from the model's bounded cache are rebuilt; training sees the same answers."""
    scenes, instances = _world(8)
    settings = TrainerSettings(epochs=2, progress=False, eval_every=0)
    kept = _model(instances, scenes, "lsp_det")
    Trainer(kept, settings).fit(instances, scenes)
    cap = kept._structure_vars // 2
    monkeypatch.setattr("lsp_torch.learning.model.STRUCTURE_VARS_MAX", cap)
    bounded = _model(instances, scenes, "lsp_det")
    Trainer(bounded, settings).fit(instances, scenes)
    assert bounded._structure_vars <= cap
    assert len(bounded._structures) < len(kept._structures)
    for a, b in zip(kept.parameters(), bounded.parameters(), strict=True):
        assert torch.equal(a, b)
    assert evaluate_instances(kept, instances, scenes) == evaluate_instances(bounded, instances, scenes)


def test_model_state_round_trip():
    scenes, instances = _world(4)
    model = _model(instances, scenes, "lsp_det")
    Trainer(model, TrainerSettings(epochs=1, progress=False, eval_every=0)).fit(instances, scenes)
    back = LSPModel.from_state_dict(model.state_dict())
    a = evaluate_instances(model, instances, scenes)["predictions"]
    b = evaluate_instances(back, instances, scenes)["predictions"]
    assert a == b


def test_normalisation_of_one_segment_scenes_is_finite():
    """Scenes where segmentation found one object (no pairs) must not turn the features into NaN."""
    import warnings

    from lsp_torch.learning.normalizer import FeatureNormalizer
    from lsp_torch.perception.features import SceneFeatures

    def one() -> SceneFeatures:
        return SceneFeatures(torch.randn(1, 5), torch.zeros(1, 1, 3), torch.zeros(1, 4), (10, 10))

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # torch warns before it returns NaN
        norm = FeatureNormalizer.fit([one(), one(), one()])
        cat, rel = norm(one())
    assert torch.isfinite(cat).all() and torch.isfinite(rel).all() and not rel.any()


def test_a_scene_with_nan_features_stops_training_with_its_name_and_leaves_the_weights():
    from lsp_torch.learning.trainer import subgradient_step

    scenes, instances = _world(4)
    model = _model(instances, scenes)
    scenes["2"].cat[1, 0] = float("nan")
    before = [w.detach().clone() for w in model.parameters()]
    optimizer = torch.optim.SGD(model.parameters(), lr=0.1)
    with pytest.raises(FloatingPointError, match="scene '2': its classifier scores are not finite"):
        subgradient_step(model, optimizer, instances, lambda i: model.candidates(i.tokens, 2), scenes.__getitem__,
                         0.1, InferenceStats())  # fmt: skip
    assert all(torch.equal(a, b) for a, b in zip(before, model.parameters(), strict=True))


def test_relation_weights_pay_their_own_l2_when_it_is_set():
    scenes, instances = _world(3)
    model = _model(instances, scenes)
    squares = [float((w.detach() ** 2).sum()) for w in model.l2_weights()]  # categories, relations, parse
    assert float(model.l2_penalty(0.3).detach()) == pytest.approx(0.15 * sum(squares))
    cheaper = 0.15 * (squares[0] + squares[2]) + 0.005 * squares[1]
    assert float(model.l2_penalty(0.3, 0.01).detach()) == pytest.approx(cheaper)
    model.l2_penalty(0.3, 0.0).backward()
    assert not model.grounding.rel_weight.grad.any() and model.grounding.cat_weight.grad.any()
