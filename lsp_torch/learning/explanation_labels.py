"""Explanation labels: what the gold explanation says of every object and pair, taught to the classifiers.

Pointing says which object a description is of, never which objects its words are false of, and the structured
hinge moves a classifier only where the gold and the loss-augmented explanations disagree on it. So words learned
from people's descriptions fire on most objects ("on" true of 95% of a synthetic scene's pairs, a landmark's noun of
half its objects) while ranking the pointed-at object first. The gold explanation (the best knowledge base in
which the description denotes the pointed-at object) says more, and every instance of it is labelled:

- *relied on* (positive): the instances the explanation's referent and the landmarks it relates to rest on: in
  "the ball on the cube", ball(t), on(t, l) and cube(l);
- *ruled out* (negative, relations): a pair ``(x, y)`` of ``∃y. r(x, y) ∧ child(y)``, one conjunct of ``x``'s
  description, where ``y`` satisfies the child (the landmark's words), ``x`` the other conjuncts (the referent's own
  words), the explanation has ``r(x, y)`` false, and making it true would change a denotation: ``x`` is not in the
  conjunction's, or the landmark is unique for each referent (a "the" under the relational reading). Every other
  object the explanation calls a ball is on no object it calls a cube, else "the ball on the cube" would denote
  two. An edge that conjoins several relations says only that one of them is false and rules nothing out;
- every other instance of the explanation's predicates on the scene: a weak negative (weight ``unlabelled``): a
  word is false of most objects, a relation of most pairs;
- *presupposed* (negative, categories; weight ``presupposed``): a "the" whose literal condition holds of a noun
  phrase made of words only ("the box", "the red box") is true of one object, so of every other object one of
  its words is false: the hinge ``max(0, margin + min_k s_k(e))`` on each. Under the relational reading a "the"
  under a relation says nothing of the objects no referent relates to and labels none.

With ``referent_words`` false only a landmark's words are labelled: the referent's own are what the structured
hinge already supervises, and labelling them confirms whatever parse the explanation used.

Training adds ``w · Σ_i u_i max(0, margin − y_i s_i) / #labelled`` per instance for relations (``w`` =
``relations``, over instances with something ruled out, or with ``relations_unruled`` every instance that relies on
a pair: in a scene with one ball "the ball in front of the cube" rules nothing out, and without it "in front of"
is taught nothing there) and for categories (``w`` = ``categories``), where ``y_i``
is +1 relied on and −1 otherwise, and ``u_i`` is 1 for the relied-on and ruled-out instances and ``unlabelled``
for the rest; the presupposed negatives add ``presupposed · mean_e max(0, margin + min_k s_k(e))``. An explanation
whose presuppositions were relaxed labels nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from lsp_torch.learning.model import Decision
from lsp_torch.semantics.graph import EvalGraph

__all__ = ["ExplanationLabelSettings", "ExplanationLabels", "explanation_label_loss"]

Pair = tuple[str, int, int]  # (relation, a, b): the instance relation(a, b)
Instance = tuple[str, int]  # (category, e)


@dataclass(frozen=True)
class ExplanationLabelSettings:
    """``conf/trainer`` ``explanation_labels`` (the defaults are conf's, held equal by a test)."""

    relations: float = 0.0  # weight of the relation labels (0: off, the paper's learner)
    categories: float = 0.0  # weight of the category labels (0: off)
    margin: float = 1.0
    unlabelled: float = 0.1  # weight of an instance the explanation neither relies on nor rules out
    referent_words: bool = True  # label the referent's own words too (else a landmark's only)
    warmup: int = 0  # epochs trained without the labels, so that they come from a parser that has learned
    presupposed: float = 0.0  # weight of the objects a "the" rules out (0: off)
    relations_unruled: bool = False  # label the relation pairs of an instance that rules nothing out too


@dataclass(frozen=True)
class ExplanationLabels:
    """The labelled instances of one gold explanation."""

    categories: list[Instance]  # relied on
    landmark_categories: list[Instance]  # relied on, and said of a landmark (a phrase under a relation)
    positives: list[Pair]  # relation pairs relied on
    negatives: list[Pair]  # relation pairs ruled out
    presupposed: list[tuple[tuple[str, ...], int, bool]]  # (a "the" phrase's words, an object it rules out, landmark?)

    @classmethod
    def of(cls, d: Decision) -> ExplanationLabels:
        if d.relaxed:
            return cls([], [], [], [], [])
        graph, s = d.candidate.graph, d.structure
        assert d.solution.x is not None
        true = [np.round(d.solution.x[v]) > 0.5 for v in s.node_vars]
        relations = np.round(d.solution.relations(s)) > 0.5

        def held(n_rels: tuple[tuple[str, bool], ...]) -> np.ndarray:
            out = np.ones((s.num_entities, s.num_entities), dtype=bool)
            for name, forward in n_rels:
                r = relations[d.rel_slots.index(name)]
                out &= r if forward else r.T
            return out

        relational = s.key[3] == "relational"
        parent = {c: i for i, n in enumerate(graph.nodes) for c in n.children}
        relied: dict[int, set[int]] = {graph.root: set(np.flatnonzero(true[graph.root]).tolist())}
        cats: set[Instance] = set()
        landmark_cats: set[Instance] = set()
        under_relation: set[int] = set()
        positives: set[Pair] = set()
        negatives: set[Pair] = set()
        for i in reversed(range(len(graph.nodes))):  # parents before children
            n, ents = graph.nodes[i], relied.get(i, set())
            if n.op == "cat":
                said = {(str(n.pred), e) for e in ents if true[i][e]}
                cats |= said
                if i in under_relation:
                    landmark_cats |= said
            elif n.op == "and":
                for c in n.children:
                    relied.setdefault(c, set()).update(ents)
                    if i in under_relation:
                        under_relation.add(c)
            elif n.op == "exists":
                child, h = n.children[0], held(n.rels)
                landmarks = {int(e2) for e1 in ents for e2 in np.flatnonzero(h[e1] & true[child])}
                relied.setdefault(child, set()).update(landmarks)
                under_relation.add(child)
                if len(n.rels) != 1:
                    continue
                (name, forward), = n.rels
                rest, whole = np.ones(s.num_entities, dtype=bool), true[i]
                p = parent.get(i)
                if p is not None and graph.nodes[p].op == "and":
                    whole = true[p]
                    for sibling in graph.nodes[p].children:
                        if sibling != i:
                            rest &= true[sibling]
                unique = relational and graph.nodes[child].mark == "the"
                for e1 in np.flatnonzero(rest):
                    for e2 in np.flatnonzero(true[child]):
                        if e1 == e2:
                            continue
                        pair = (name, int(e1), int(e2)) if forward else (name, int(e2), int(e1))
                        if h[e1, e2] and e1 in ents:
                            positives.add(pair)
                        elif not h[e1, e2] and (unique or not whole[e1]):
                            negatives.add(pair)
        presupposed = [(words, e, i in under_relation) for i, words in _word_phrases(graph, relational)
                       if true[i].sum() == 1 for e in np.flatnonzero(~true[i]).tolist()]  # fmt: skip
        return cls(sorted(cats), sorted(landmark_cats), sorted(positives), sorted(negatives - positives),
                   presupposed)  # fmt: skip


def _word_phrases(graph: EvalGraph, relational: bool) -> list[tuple[int, tuple[str, ...]]]:
    """The "the"-marked nodes whose set is a conjunction of words (no relation), with their words; under the
    relational reading not those under a relation, whose "the" counts landmarks per referent."""
    under = {n.children[0] for n in graph.nodes if n.op == "exists"} if relational else set()

    def words(i: int) -> tuple[str, ...] | None:
        n = graph.nodes[i]
        if n.op == "cat":
            return (str(n.pred),)
        if n.op == "all":
            return ()
        if n.op == "and":
            parts = [words(c) for c in n.children]
            return None if any(p is None for p in parts) else tuple(w for p in parts if p for w in p)
        return None

    out = []
    for i, n in enumerate(graph.nodes):
        ws = words(i) if n.mark == "the" and i not in under else None
        if ws:
            out.append((i, tuple(sorted(set(ws)))))
    return out


def _hinge(scores: torch.Tensor, positive: int, weights: torch.Tensor, margin: float) -> torch.Tensor:
    """``Σ u max(0, margin − y s)`` over scores whose first ``positive`` are labelled +1, the rest −1."""
    sign = torch.ones_like(scores)
    sign[positive:] = -1.0
    return (weights * torch.clamp(margin - sign * scores, min=0.0)).sum()


def explanation_label_loss(
    gold: Decision,
    cat: torch.Tensor,
    rel: torch.Tensor,
    cat_index: dict[str, int],
    rel_index: dict[str, int],
    settings: ExplanationLabelSettings,
) -> torch.Tensor | None:
    """The labels' hinge for one instance (``cat``/``rel``: the scene's ``[C, E]``/``[R, E, E]`` scores); None when
    they teach nothing."""
    if settings.relations == 0 and settings.categories == 0 and settings.presupposed == 0:
        return None
    labels = ExplanationLabels.of(gold)
    E = gold.structure.num_entities
    terms = []
    said = labels.categories if settings.referent_words else labels.landmark_categories
    if settings.categories > 0 and said:
        known = set(said)
        words = set(gold.cat_slots) if settings.referent_words else {p for p, _ in said}
        others = [(p, e) for p in gold.cat_slots for e in range(E) if p in words and (p, e) not in known]
        inst = said + others
        scores = cat[[cat_index[p] for p, _ in inst], [e for _, e in inst]]
        u = torch.tensor([1.0] * len(known) + [settings.unlabelled] * len(others), dtype=cat.dtype)
        terms.append(settings.categories * _hinge(scores, len(known), u, settings.margin) / len(known))
    if settings.relations > 0 and (labels.negatives or (settings.relations_unruled and labels.positives)):
        known_pairs = set(labels.positives) | set(labels.negatives)
        others_r = [(p, a, b) for p in gold.rel_slots for a in range(E) for b in range(E)
                    if a != b and (p, a, b) not in known_pairs]  # fmt: skip
        pairs = labels.positives + labels.negatives + others_r
        scores = rel[[rel_index[p] for p, _, _ in pairs], [a for _, a, _ in pairs], [b for _, _, b in pairs]]
        u = torch.tensor([1.0] * len(known_pairs) + [settings.unlabelled] * len(others_r), dtype=rel.dtype)
        terms.append(settings.relations * _hinge(scores, len(labels.positives), u, settings.margin) / len(known_pairs))
    ruled_out = [(ws, e) for ws, e, landmark in labels.presupposed if landmark or settings.referent_words]
    if settings.presupposed > 0 and ruled_out:
        lowest = torch.stack([cat[[cat_index[w] for w in ws], e].min() for ws, e in ruled_out])
        terms.append(settings.presupposed * torch.clamp(settings.margin + lowest, min=0.0).mean())
    return torch.stack(terms).sum() if terms else None
