"""Weakly supervised max-margin training by batched stochastic subgradient descent (section III-D).

For each instance (utterance z, scene d, pointed-at denotation γ*): take the k best parses under the current
parse weights; over parses and knowledge bases, find the best explanation consistent with γ* (the
gold-constrained ILP) and the best loss-augmented one (Hamming loss on the root denotation); the structured
hinge ``max(0, f(ŷ) + Δ(ŷ) − f(y*))`` plus ``λ/2 ‖θ‖²`` is computed in torch on the chosen structures, so
autograd gives the subgradient for the perceptual classifiers and the parse scorer together. LSP+det enforces
the presuppositions in both problems; an instance whose presuppositions no parse can meet is relaxed and counted.
"""

from __future__ import annotations

import logging
import pickle
import resource
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import numpy as np
import torch
from tqdm import tqdm

from lsp_torch.errors import InputError, first_line
from lsp_torch.inference.ilp import ProblemKind
from lsp_torch.io import atomic_torch_save
from lsp_torch.learning.calibration import CalibrationSettings, calibrate
from lsp_torch.learning.data import Instance
from lsp_torch.learning.exclusivity import ExclusivitySettings
from lsp_torch.learning.explanation_labels import ExplanationLabelSettings, explanation_label_loss
from lsp_torch.learning.knowledge_loss import KnowledgeLoss
from lsp_torch.learning.model import Candidate, InferenceStats, LSPModel
from lsp_torch.learning.object_kind import ObjectKindSettings
from lsp_torch.learning.priors import build_priors
from lsp_torch.learning.shape_bias import ShapeBiasSettings
from lsp_torch.perception.features import SceneFeatures

__all__ = ["TrainerSettings", "Trainer", "EpochLogger", "Step", "evaluate_instances", "hinge_terms", "subgradient_step"]

log = logging.getLogger(__name__)
CHECKPOINT = "checkpoint.pt"


def peak_rss_mb() -> float:
    """This process's peak resident memory so far, in MB (what an out-of-memory kill is decided on)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10  # bytes on macOS, KB on Linux


@dataclass(frozen=True)
class TrainerSettings:
    """``conf/trainer`` (the defaults are conf's, held equal by a test)."""

    epochs: int = 4
    batch_size: int = 16
    lr: float = 0.1
    l2: float = 0.3
    l2_relations: float | None = None  # the relation classifiers' own λ (None: ``l2``)
    optimizer: str = "adagrad"  # "sgd" | "adagrad" | "adam"
    reparse_every: int = 1  # re-run the chart with the current parse weights every n epochs
    seed: int = 0
    progress: bool = True
    eval_every: int = 1
    eval_train_limit: int = 100  # training accuracy on at most this many instances (0: all)
    average: bool = False  # evaluate and keep the running average of the parameters over all steps
    exclusivity: ExclusivitySettings = ExclusivitySettings()  # words that never describe one object
    knowledge_loss: float = 0.0  # weight of the gold knowledge base in the loss (0: the root's denotation only)
    explanation_labels: ExplanationLabelSettings = ExplanationLabelSettings()  # what the gold explanation says
    shape_bias: ShapeBiasSettings = ShapeBiasSettings()  # category features object nouns do not read
    object_kind: ObjectKindSettings = ObjectKindSettings()  # some object noun is true of every segment
    calibration: CalibrationSettings = CalibrationSettings()  # biases moved to the explanations' thresholds


class EpochLogger(Protocol):
    def epoch(self, epoch: int, metrics: dict[str, float], model: LSPModel) -> None: ...


def _optimizer(name: str, params: list[torch.nn.Parameter], lr: float) -> torch.optim.Optimizer:
    if name == "sgd":
        return torch.optim.SGD(params, lr=lr)
    if name == "adagrad":
        return torch.optim.Adagrad(params, lr=lr)
    if name == "adam":
        return torch.optim.Adam(params, lr=lr)
    raise ValueError(f"unknown optimizer {name!r}; known: sgd, adagrad, adam")


def hinge_terms(
    model: LSPModel,
    inst: Instance,
    cands: list[Candidate],
    cat: torch.Tensor,
    rel: torch.Tensor,
    stats: InferenceStats,
    knowledge_weight: float = 0.0,
    labels: ExplanationLabelSettings | None = None,
) -> torch.Tensor | None:
    """The structured hinge of one instance as a torch scalar (None when it teaches nothing); with a
    ``knowledge_weight`` the loss also counts the gold knowledge base (``learning.knowledge_loss``), with ``labels``
    the hinge of the instances the gold explanation labels (``learning.explanation_labels``)."""
    if not cands or inst.gold is None:
        stats.no_parse += 1
        return None
    pscores = model.parse_scorer([c.parse.features for c in cands])
    ps_np = pscores.detach().numpy()
    cat_np, rel_np = cat.detach().numpy().astype(np.float64), rel.detach().numpy().astype(np.float64)
    gold = model.decide(cands, ps_np, cat_np, rel_np, ProblemKind.GOLD, inst.gold, stats)
    if gold is None:
        stats.gold_infeasible += 1
        return None
    knowledge = None
    if knowledge_weight > 0:
        cs, rs = model.slot_scores(gold.cat_slots, gold.rel_slots, cat_np, rel_np)
        knowledge = KnowledgeLoss.of(gold.cat_slots, gold.rel_slots, gold.solution.categories(gold.structure),
                                     gold.solution.relations(gold.structure), cs, rs, knowledge_weight)  # fmt: skip
    loss = model.decide(cands, ps_np, cat_np, rel_np, ProblemKind.LOSS, inst.gold, stats, knowledge=knowledge)
    if loss is None:
        return None
    idx = {id(c.parse): i for i, c in enumerate(cands)}
    f_gold = model.score_decision(gold, pscores[idx[id(gold.candidate.parse)]], cat, rel)
    f_loss = model.score_decision(loss, pscores[idx[id(loss.candidate.parse)]], cat, rel)
    delta = float((loss.solution.root(loss.structure) != inst.gold).sum())
    if knowledge is not None:
        delta += knowledge.delta(loss.cat_slots, loss.rel_slots, loss.solution.categories(loss.structure),
                                 loss.solution.relations(loss.structure))  # fmt: skip
    hinge = torch.clamp(f_loss + delta - f_gold, min=0.0)
    extra = None if labels is None else explanation_label_loss(gold, cat, rel, model.grounding.cat_index,
                                                                model.grounding.rel_index, labels)  # fmt: skip
    return hinge if extra is None else hinge + extra


def _cached(cands: dict[tuple, list[Candidate]], inst: Instance) -> list[Candidate]:
    """The candidates charted for this instance's utterance at the start of the epoch."""
    return cands[tuple(t.text for t in inst.tokens)]


class Step(NamedTuple):
    """What one subgradient step saw: the batch's weighted mean hinge, its total weight, and how many of its
    instances had a hinge term (the others had no parse or no feasible gold explanation)."""

    hinge: float
    weight: float
    terms: int


def subgradient_step(
    model: LSPModel,
    optimizer: torch.optim.Optimizer,
    batch: Sequence[Instance],
    candidates: Callable[[Instance], list[Candidate]],
    features: Callable[[str], SceneFeatures],
    l2: float,
    stats: InferenceStats,
    prior: Callable[[torch.Tensor], torch.Tensor] | None = None,
    knowledge_weight: float = 0.0,
    labels: ExplanationLabelSettings | None = None,
    l2_relations: float | None = None,
    relation_prior: Callable[[torch.Tensor], torch.Tensor] | None = None,
) -> Step:
    """One minibatch step: the instance-weighted mean structured hinge (with the explanation labels' term when they
    are on) plus ``λ/2 ‖θ‖²`` (plus a ``prior`` on
    each scene's category scores, averaged over the batch's scenes), differentiated by autograd (the L2 step is
    taken even when no instance has a hinge term). Used by batch training and by the interactive learner alike."""
    optimizer.zero_grad()
    scores: dict[str, tuple[torch.Tensor, torch.Tensor]] = {}  # one forward pass per scene of the batch
    losses = []
    weight = 0.0
    for inst in batch:
        if inst.scene_id not in scores:
            scores[inst.scene_id] = model.scene_scores(features(inst.scene_id))
            if not all(bool(torch.isfinite(t).all()) for t in scores[inst.scene_id]):
                raise FloatingPointError(f"scene {inst.scene_id!r}: its classifier scores are not finite (NaN "
                                         "or infinite features, or weights that diverged); nothing was updated")
        cat, rel = scores[inst.scene_id]
        h = hinge_terms(model, inst, candidates(inst), cat, rel, stats, knowledge_weight, labels)
        weight += inst.weight
        if h is not None:
            losses.append(h * inst.weight)
    hinge = torch.stack(losses).sum() / max(weight, 1.0) if losses else torch.zeros(())
    loss = hinge + model.l2_penalty(l2, l2_relations)
    if prior is not None and scores:
        loss = loss + torch.stack([prior(cat) for cat, _ in scores.values()]).mean()
    if relation_prior is not None and scores:
        loss = loss + torch.stack([relation_prior(rel) for _, rel in scores.values()]).mean()
    loss.backward()
    optimizer.step()
    return Step(float(hinge.detach()), weight, len(losses))


def evaluate_instances(
    model: LSPModel, instances: Sequence[Instance], features: dict[str, SceneFeatures],
    stats: InferenceStats | None = None,
) -> dict[str, Any]:
    """Denotation accuracy (exactly the target's segment), overall and on relational descriptions."""
    correct = total = rel_correct = rel_total = 0
    predictions = []
    for inst in instances:
        d = model.predict(inst.tokens, features[inst.scene_id], stats)
        ok = False
        pred: list[int] = []
        if d is not None:
            pred = d.referents
            ok = inst.target is not None and pred == [inst.target]
        correct += ok * inst.weight
        total += inst.weight
        if inst.relational:
            rel_correct += ok * inst.weight
            rel_total += inst.weight
        predictions.append({"text": inst.text, "scene": inst.scene_id, "predicted": pred, "target": inst.target,
                            "correct": bool(ok), "weight": inst.weight,
                            "parse": str(d.candidate.parse.term) if d is not None else None})  # fmt: skip
    return {"accuracy": correct / max(total, 1), "accuracy_relational": rel_correct / max(rel_total, 1),
            "examples": total, "relational_examples": rel_total, "predictions": predictions}  # fmt: skip


class Trainer:
    """Runs epochs of minibatch subgradient steps; checkpoints atomically after each epoch."""

    def __init__(
        self,
        model: LSPModel,
        settings: TrainerSettings,
        checkpoint_dir: Path | None = None,
        logger: EpochLogger | None = None,
        extra_state: Callable[[], dict] | None = None,
    ) -> None:
        self.model = model
        self.settings = settings
        self.checkpoint_dir = checkpoint_dir
        self.logger = logger
        self.extra_state = extra_state
        self.optimizer = _optimizer(settings.optimizer, model.parameters(), settings.lr)
        self.history: list[dict[str, float]] = []
        #: The held-out evaluation of the last epoch (the trained model's, when ``fit`` ran to the end).
        self.held_out_result: dict[str, Any] | None = None
        self.start_epoch = 0
        self._avg: list[torch.Tensor] = [p.detach().clone() for p in model.parameters()]
        self._avg_steps = 0

    def resume(self) -> bool:
        """Load the last checkpoint, if any; returns whether one was found."""
        if self.checkpoint_dir is None or not (self.checkpoint_dir / CHECKPOINT).is_file():
            return False
        path = self.checkpoint_dir / CHECKPOINT
        try:
            state = torch.load(path, weights_only=False)
            self.model.grounding.load_state_dict(state["model"]["grounding"])
            self.model.parse_scorer.load_state_dict(state["model"]["parse_scorer"])
            self.optimizer.load_state_dict(state["optimizer"])
        except (RuntimeError, KeyError, ValueError, EOFError, pickle.UnpicklingError) as e:
            raise InputError(f"{path}: this checkpoint does not fit the model being trained ({first_line(e)}); "
                             "it comes from another seed, corpus or lexicon, or is damaged: give another run_dir= "
                             "or set trainer.overwrite=true") from e  # fmt: skip
        if "average" in state:
            self._avg, self._avg_steps = state["average"]["params"], state["average"]["steps"]
        self.history = state["history"]
        self.start_epoch = state["epoch"] + 1
        log.info("resumed from %s at epoch %d", self.checkpoint_dir / CHECKPOINT, self.start_epoch)
        return True

    def _save(self, epoch: int) -> None:
        if self.checkpoint_dir is None:
            return
        state = {"epoch": epoch, "model": self.model.state_dict(), "optimizer": self.optimizer.state_dict(),
                 "history": self.history, "trainer": self.settings.__dict__,
                 "average": {"params": self._avg, "steps": self._avg_steps}}  # fmt: skip
        if self.extra_state is not None:
            state.update(self.extra_state())
        atomic_torch_save(state, self.checkpoint_dir / CHECKPOINT)

    @torch.no_grad()
    def _accumulate(self) -> None:
        self._avg_steps += 1
        for a, p in zip(self._avg, self.model.parameters(), strict=True):
            a += (p.detach() - a) / self._avg_steps

    @contextmanager
    def _averaged(self) -> Iterator[None]:
        """The averaged parameters in place of the current ones (when averaging is on)."""
        if not self.settings.average or not self._avg_steps:
            yield
            return
        params = self.model.parameters()
        saved = [p.detach().clone() for p in params]
        with torch.no_grad():
            for p, a in zip(params, self._avg, strict=True):
                p.copy_(a)
        try:
            yield
        finally:
            with torch.no_grad():
                for p, v in zip(params, saved, strict=True):
                    p.copy_(v)

    @torch.no_grad()
    def _chart(self, train: Sequence[Instance]) -> dict[tuple, list[Candidate]]:
        """The k best parses of each distinct training utterance under the current parse weights."""
        cands: dict[tuple, list[Candidate]] = {}
        for inst in train:
            key = tuple(t.text for t in inst.tokens)
            if key not in cands:
                cands[key] = self.model.candidates(inst.tokens, self.model.settings.k_train)
        return cands

    def _evaluate(self, epoch: int, train: Sequence[Instance], features: dict[str, SceneFeatures],
                  held_out: Sequence[Instance] | None) -> dict[str, float]:  # fmt: skip
        """Training accuracy (on the first ``eval_train_limit`` instances) and held-out accuracy; the last
        epoch's held-out result is kept as the fold's."""
        s = self.settings
        sample = train[: s.eval_train_limit] if s.eval_train_limit else train
        out: dict[str, float] = {}
        with self._averaged():
            out["train_accuracy"] = evaluate_instances(self.model, sample, features)["accuracy"]
            if held_out:
                result = evaluate_instances(self.model, held_out, features)
                out["heldout_accuracy"] = result["accuracy"]
                if epoch + 1 == s.epochs:
                    self.held_out_result = result
        return out

    def fit(
        self,
        train: Sequence[Instance],
        features: dict[str, SceneFeatures],
        held_out: Sequence[Instance] | None = None,
        description: str = "train",
    ) -> list[dict[str, float]]:
        """Train from ``start_epoch`` to the last epoch; returns the per-epoch metrics (also in ``history``)."""
        s = self.settings
        model = self.model
        if s.average and s.calibration.rounds:
            raise ValueError("trainer.calibration.rounds > 0 moves the trained biases, which trainer.average=true "
                             "then replaces by their running average; set one of them off")
        cands: dict[tuple, list[Candidate]] = {}
        blocks = features[train[0].scene_id].cat_blocks if train else {}
        priors = build_priors(train, model, blocks, s, description)
        for epoch in range(self.start_epoch, s.epochs):
            t0 = time.perf_counter()
            if epoch == self.start_epoch or epoch % s.reparse_every == 0:
                cands = self._chart(train)
            order = np.random.default_rng([s.seed, epoch]).permutation(len(train))
            stats = InferenceStats()
            total_loss = total_weight = 0.0
            bar = tqdm(range(0, len(order), s.batch_size), desc=f"{description} epoch {epoch + 1}/{s.epochs}",
                       disable=not s.progress, leave=False)  # fmt: skip
            for start in bar:
                batch = [train[i] for i in order[start : start + s.batch_size]]
                labels = s.explanation_labels if epoch >= s.explanation_labels.warmup else None
                warm = epoch >= s.exclusivity.warmup
                step = subgradient_step(model, self.optimizer, batch, partial(_cached, cands), features.__getitem__,
                                        s.l2, stats, priors.on_categories(warm), s.knowledge_loss, labels,
                                        s.l2_relations, priors.on_relations(warm))  # fmt: skip
                priors.project(model)
                if s.average:
                    self._accumulate()
                total_loss += step.hinge * step.weight
                total_weight += step.weight
                bar.set_postfix(hinge=f"{total_loss / max(total_weight, 1):.3f}")
            calibrated = {}
            if epoch + 1 == s.epochs and s.calibration.rounds:
                report = calibrate(model, train, partial(_cached, cands), features.__getitem__, s.calibration)
                calibrated = {f"calibration_{k}": v for k, v in report.rounds[-1].items()}
            metrics: dict[str, float] = {
                "epoch": epoch,
                "hinge": total_loss / max(total_weight, 1.0),
                "integral_rate": stats.integral_rate,
                "milp_fallbacks": float(stats.fallbacks),
                "presupposition_relaxed": float(stats.relaxed),
                "gold_infeasible": float(stats.gold_infeasible),
                "solve_seconds": stats.solve_seconds,
                "solves": float(stats.solves),
                "pruned": float(stats.pruned),
                "unrelaxed": float(stats.unrelaxed),
                **calibrated,
            }
            if s.eval_every and ((epoch + 1) % s.eval_every == 0 or epoch + 1 == s.epochs):
                metrics |= self._evaluate(epoch, train, features, held_out)
            metrics["epoch_seconds"] = time.perf_counter() - t0
            metrics["peak_rss_mb"] = peak_rss_mb()
            self.history.append(metrics)
            if self.logger is not None:
                self.logger.epoch(epoch, metrics, model)
            self._save(epoch)
            log.info("%s epoch %d: %s", description, epoch + 1,
                     ", ".join(f"{k}={v:.3f}" for k, v in metrics.items() if k != "epoch"))  # fmt: skip
        if s.average and self._avg_steps:
            with torch.no_grad():
                for p, a in zip(model.parameters(), self._avg, strict=True):
                    p.copy_(a)  # the trained model is the average
        return self.history
