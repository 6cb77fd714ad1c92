"""Calibration: each classifier's threshold moved to where the training descriptions' explanations put it.

The structured hinge asks only that the pointed-at object win, so a word's score ranks objects but its zero means
little: "cup" fires on most objects, "on" on most pairs. The gold explanation of a training description (the best
knowledge base in which it denotes the pointed-at object) says where the zero belongs: its presuppositions force
the words of "the cup" false of every other cup the classifier fires on, and its own words true of the target,
while every instance nothing forces keeps the sign of its score. For each predicate the bias shifts to the
threshold that agrees with most of those truth values (pooled over the training descriptions; ties to the
smallest shift), which changes no ranking, only where each word starts to hold and, with it, how the knowledge
base trades one word of a conjunction against another ("the blue cube" met by calling the cube not blue). The
explanations then change with the biases, so it runs for a few rounds.

A relation is seldom forced false: in GRE3D3's one-ball scenes "the ball in front of the cube" rules nothing out,
so "in front of" keeps holding of most pairs. ``rule="youden"`` instead puts each predicate's threshold where it
best tells the instances the explanations rely on from all instances of the training scenes (every object for a
category, every ordered pair of two for a relation): the most true positive rate less false positive rate, the
unlabelled instances counted as false. Where the relied-on instances are a sample of the true ones that does not
depend on their scores, that is the threshold that does the same for the instances that do hold: the unlabelled
true ones lower both rates alike.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from lsp_torch.inference.ilp import ProblemKind
from lsp_torch.learning.data import Instance
from lsp_torch.learning.explanation_labels import ExplanationLabels
from lsp_torch.learning.model import Candidate, LSPModel
from lsp_torch.perception.features import SceneFeatures

#: Per scene, the instances some training explanation relies on: ``(category, object)`` and
#: ``(relation, first, second)``.
Relied = dict[str, set[tuple[str, int] | tuple[str, int, int]]]

__all__ = ["CalibrationSettings", "CalibrationReport", "RULES", "best_shift", "calibrate"]

#: How a threshold is chosen: from the instances the explanations decide, or by Youden's J between the instances
#: they rely on and all instances of the training scenes.
RULES = ("explained", "youden")


@dataclass(frozen=True)
class CalibrationSettings:
    """``conf/trainer`` ``calibration`` (the defaults are conf's, held equal by a test)."""

    rounds: int = 0  # rounds of re-explaining the training descriptions and moving the biases (0: off)
    relations: bool = True  # move the relation classifiers' biases too
    categories: bool = True  # move the category classifiers' biases
    rule: str = "explained"  # one of RULES

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"trainer.calibration.rule: {self.rule!r}, not one of {RULES}")


@dataclass
class CalibrationReport:
    """What calibration did: per round, the mean absolute shift and the share of labels the biases agree with
    before and after it."""

    shifts: dict[str, float] = field(default_factory=dict)  # predicate -> total bias shift over the rounds
    rounds: list[dict[str, float]] = field(default_factory=list)


def best_shift(scores: np.ndarray, labels: np.ndarray, balanced: bool = False) -> float:
    """The bias shift ``δ`` for which ``scores + δ > 0`` agrees with the most ``labels`` (``balanced``: the most
    true positive rate plus true negative rate), the threshold taken halfway between two neighbouring scores (or 0
    where no threshold does better than the current one)."""
    s = np.asarray(scores, dtype=np.float64)
    y = np.asarray(labels, dtype=bool)
    order = np.argsort(s, kind="stable")
    s, y = s[order], y[order]
    w = np.where(y, 1.0 / max(int(y.sum()), 1), 1.0 / max(int((~y).sum()), 1)) if balanced else np.ones(len(y))
    # Threshold between s[k-1] and s[k]: the first k are called false, the rest true.
    agree = np.concatenate([[0], np.cumsum(w * ~y)]) + np.concatenate([np.cumsum((w * y)[::-1])[::-1], [0]])
    cuts = np.concatenate([[s[0] - 1.0], (s[:-1] + s[1:]) / 2, [s[-1] + 1.0]]) if len(s) else np.zeros(1)
    distinct = np.concatenate([[True], s[1:] > s[:-1], [True]]) if len(s) else np.ones(1, bool)
    current = float((w * (~y & (s <= 0))).sum() + (w * (y & (s > 0))).sum())
    best = agree[distinct].max()
    if best <= current + 1e-12:
        return 0.0
    chosen = cuts[distinct][agree[distinct] >= best - 1e-12]
    return float(-chosen[np.argmin(np.abs(chosen))])


@torch.no_grad()
def _explained(
    model: LSPModel,
    train: Sequence[Instance],
    candidates: Callable[[Instance], list[Candidate]],
    features: Callable[[str], SceneFeatures],
    relations: bool,
) -> tuple[dict[str, list[tuple[float, bool]]], dict[str, list[tuple[float, bool]]], Relied, int]:
    """Per predicate, the (score, truth value) of each instance a training description's gold explanation
    decides: those it relies on (true) and those its presuppositions make false (ruled out, or false although
    their score is positive). The rest keep the sign of their score whatever the threshold and say nothing of
    it. Also, per scene, the relation pairs some explanation relies on, and how many descriptions had an
    explanation that met its presuppositions."""
    cats: dict[str, list[tuple[float, bool]]] = {}
    rels: dict[str, list[tuple[float, bool]]] = {}
    relied: Relied = {}
    explained = 0
    for inst in train:
        cands = candidates(inst)
        if not cands or inst.gold is None:
            continue
        ps = model.parse_scorer([c.parse.features for c in cands]).numpy()
        cat_np, rel_np = model.numpy_scores(features(inst.scene_id))
        d = model.decide(cands, ps, cat_np, rel_np, ProblemKind.GOLD, inst.gold)
        if d is None or d.relaxed:
            continue
        explained += 1
        labels = ExplanationLabels.of(d)
        relied.setdefault(inst.scene_id, set()).update(labels.categories)
        g = model.grounding
        truth = np.round(d.solution.categories(d.structure)) > 0.5
        said: dict[tuple[str, int], bool] = {inst_: True for inst_ in labels.categories}
        for k, p in enumerate(d.cat_slots):
            for e in np.flatnonzero(~truth[k] & (cat_np[g.cat_index[p]] > 0)):
                said.setdefault((p, int(e)), False)
        for words, e, _ in labels.presupposed:
            for p in words:
                if not truth[d.cat_slots.index(p), e]:
                    said.setdefault((p, e), False)
        for (p, e), y in said.items():
            cats.setdefault(p, []).append((float(cat_np[g.cat_index[p], e]), y))
        if not relations:
            continue
        r_truth = np.round(d.solution.relations(d.structure)) > 0.5
        relied.setdefault(inst.scene_id, set()).update(labels.positives)
        pairs: dict[tuple[str, int, int], bool] = {pair: True for pair in labels.positives}
        for pair in labels.negatives:
            pairs.setdefault(pair, False)
        for k, p in enumerate(d.rel_slots):
            forced = ~r_truth[k] & (rel_np[g.rel_index[p]] > 0)
            np.fill_diagonal(forced, False)
            for a, b in zip(*np.nonzero(forced), strict=True):
                pairs.setdefault((p, int(a), int(b)), False)
        for (p, a, b), y in pairs.items():
            rels.setdefault(p, []).append((float(rel_np[g.rel_index[p], a, b]), y))
    return cats, rels, relied, explained


def _relied_against_all(
    model: LSPModel, relied: Relied, scenes: Sequence[str], features: Callable[[str], SceneFeatures]
) -> tuple[dict[str, list[tuple[float, bool]]], dict[str, list[tuple[float, bool]]]]:
    """Per category and per relation some explanation relies on, the (score, relied on) of every object, and of
    every ordered pair of two objects, of the training scenes."""
    g = model.grounding
    used = {k for on in relied.values() for k in on}
    cats: dict[str, list[tuple[float, bool]]] = {k[0]: [] for k in sorted(used) if len(k) == 2}
    rels: dict[str, list[tuple[float, bool]]] = {k[0]: [] for k in sorted(used) if len(k) == 3}
    for sid in scenes:
        cat_np, rel_np = model.numpy_scores(features(sid))
        on = relied.get(sid, set())
        n = cat_np.shape[-1]
        for p, out in cats.items():
            out += [(float(cat_np[g.cat_index[p], e]), (p, e) in on) for e in range(n)]
        for p, out in rels.items():
            m = rel_np[g.rel_index[p]]
            out += [(float(m[a, b]), (p, a, b) in on) for a in range(n) for b in range(n) if a != b]
    return cats, rels


def calibrate(
    model: LSPModel,
    train: Sequence[Instance],
    candidates: Callable[[Instance], list[Candidate]],
    features: Callable[[str], SceneFeatures],
    settings: CalibrationSettings,
) -> CalibrationReport:
    """Move the biases of ``model``'s classifiers in place (see the module docstring)."""
    report = CalibrationReport()
    g = model.grounding
    youden = settings.rule == "youden"
    scenes = sorted({inst.scene_id for inst in train})
    for _ in range(settings.rounds):
        cats, rels, relied, explained = _explained(model, train, candidates, features, settings.relations)
        if youden:
            cats, all_rels = _relied_against_all(model, relied, scenes, features)
            rels = all_rels if settings.relations else {}
        moved, agree_before, agree_after, n = [], 0, 0, 0
        tables = [(cats, g.cat_index, g.cat_bias)] if settings.categories else []
        tables.append((rels, g.rel_index, g.rel_bias))
        for table, index, bias in tables:
            for p, labelled in table.items():
                s = np.array([v for v, _ in labelled])
                y = np.array([t for _, t in labelled], dtype=bool)
                delta = best_shift(s, y, youden)
                agree_before += int(((s > 0) == y).sum())
                agree_after += int(((s + delta > 0) == y).sum())
                n += len(s)
                with torch.no_grad():
                    bias[index[p]] += delta
                report.shifts[p] = report.shifts.get(p, 0.0) + delta
                moved.append(abs(delta))
        report.rounds.append({"explained": float(explained), "mean_abs_shift": float(np.mean(moved)) if moved else 0.0,
                              "agreement_before": agree_before / max(n, 1), "agreement_after": agree_after / max(n, 1)})
    return report
