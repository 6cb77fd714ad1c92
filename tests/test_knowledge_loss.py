"""The gold knowledge base in the loss: the loss-augmented problem maximises exactly f + Δ, and it teaches the
landmark's words."""

import pytest

from lsp_torch.inference.ilp import ProblemKind
from lsp_torch.learning.knowledge_loss import KnowledgeLoss
from lsp_torch.learning.model import InferenceStats, LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import TrainerSettings, hinge_terms
from lsp_torch.semantics.lexicon import induce_lexicon
from tests.test_exclusivity import _cube_scores, _landmark_world


def _untrained() -> tuple[LSPModel, dict, list]:
    scenes, insts = _landmark_world()
    lex = induce_lexicon([i.text for i in insts], "lsp_det")
    model = LSPModel(lex, FeatureNormalizer.fit(scenes.values()), 8, 2, ModelSettings(determiners="lsp_det"), "lp",
                     seed=0, init_scale=0.1)  # fmt: skip
    return model, scenes, insts


@pytest.mark.parametrize("weight", [0.5, 1.0])
def test_loss_augmented_total_is_score_plus_both_losses(weight: float) -> None:
    model, scenes, insts = _untrained()
    for inst in insts[:6]:
        cands = model.candidates(inst.tokens, 6)
        cat, rel = model.scene_scores(scenes[inst.scene_id])
        pscores = model.parse_scorer([c.parse.features for c in cands])
        ps, cn, rn = pscores.detach().numpy(), cat.detach().numpy().astype(float), rel.detach().numpy().astype(float)
        gold = model.decide(cands, ps, cn, rn, ProblemKind.GOLD, inst.gold)
        cs, rs = model.slot_scores(gold.cat_slots, gold.rel_slots, cn, rn)
        kb = KnowledgeLoss.of(gold.cat_slots, gold.rel_slots, gold.solution.categories(gold.structure),
                              gold.solution.relations(gold.structure), cs, rs, weight)  # fmt: skip
        loss = model.decide(cands, ps, cn, rn, ProblemKind.LOSS, inst.gold, knowledge=kb)
        idx = {id(c.parse): i for i, c in enumerate(cands)}
        f_loss = float(model.score_decision(loss, pscores[idx[id(loss.candidate.parse)]], cat, rel).detach())
        d_kb = kb.delta(loss.cat_slots, loss.rel_slots, loss.solution.categories(loss.structure),
                        loss.solution.relations(loss.structure))  # fmt: skip
        d_root = float((loss.solution.root(loss.structure) != inst.gold).sum())
        assert loss.total == pytest.approx(f_loss + d_kb + d_root, abs=1e-4)
        assert kb.delta(gold.cat_slots, gold.rel_slots, gold.solution.categories(gold.structure),
                        gold.solution.relations(gold.structure)) == 0.0  # fmt: skip
        plain = hinge_terms(model, inst, cands, cat, rel, InferenceStats())
        with_kb = hinge_terms(model, inst, cands, cat, rel, InferenceStats(), weight)
        assert float(with_kb.detach()) >= float(plain.detach()) - 1e-5 >= -1e-5  # a larger loss bounds more


def test_the_gold_knowledge_base_teaches_the_landmark_word() -> None:
    targets, landmarks = _cube_scores(knowledge_loss=1.0)
    plain_targets, plain_landmarks = _cube_scores()
    assert (targets < 0).all() and (landmarks > 0).all()
    # the classifiers move toward the gold knowledge base with a margin: further apart than without it
    assert (landmarks - targets).min() > (plain_landmarks - plain_targets).min()
    assert TrainerSettings().knowledge_loss == 0.0  # off by default: the paper's loss
