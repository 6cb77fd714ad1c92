"""Ground a sentence: which object a description refers to, how sure the model is, and what it read.

``ground(model, features, text)`` is the one implementation; ``Grounder`` applies it to a run's corpus scenes
(with the fold model that held the scene out) or to any picture, and the page's find mode applies it to the
live model. A ``Grounding`` holds the chosen segment and its box, the margin to the second-best segment, the
best parse's logical form, each noun phrase's denotation with the segments its classifiers would pick on their
own, what each determiner demanded, the words' scores on the referent, and, where the model is unsure (a margin
below ``margin``, or a "the" phrase whose classifiers fit several segments or none), the question to ask.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lsp_torch.errors import InputError
from lsp_torch.inference.solve import make_solver
from lsp_torch.learning.model import LSPModel
from lsp_torch.perception.draw import draw_boxes
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.perception.scene import read_image
from lsp_torch.runs import RunModels, RunRequestError
from lsp_torch.semantics.graph import BoolKB, EvalGraph, evaluate
from lsp_torch.semantics.tokens import tokenize

__all__ = ["Grounder", "Grounding", "Phrase", "ground", "draw_grounding", "GroundingError"]


class GroundingError(InputError):
    """Text the model cannot read at all (empty, or no word it knows)."""


@dataclass
class Phrase:
    """One noun phrase of the best parse: the set it denotes in the chosen knowledge base, and the segments its
    own words' classifiers pick (score > 0) before any determiner constrains them."""

    label: str  # its predicates, e.g. "red ∧ cube"
    determiner: str | None  # "the", "a", or None
    denotation: list[int]
    candidates: list[int]
    referent: bool  # the root phrase (what the description is about)
    scores: dict[str, float] = field(default_factory=dict)  # its category words on the object it denotes

    @property
    def demand(self) -> str:
        """What the determiner asked for, in words."""
        n = len(self.candidates)
        if self.determiner is None:
            return f"{self.label}: {n} candidate{'s' * (n != 1)}"
        held = "holds" if n == 1 else "forced on the knowledge base" if self.denotation else "relaxed"
        return f"{self.determiner} {self.label}: {n} candidate{'s' * (n != 1)}, presupposition {held}"


@dataclass
class Grounding:
    text: str
    segment: int | None
    box: tuple[int, int, int, int] | None
    margin: float | None  # the best total minus the second-best segment's (None with one segment or none)
    parse: str | None
    phrases: list[Phrase] = field(default_factory=list)
    landmarks: list[int] = field(default_factory=list)
    relation_scores: dict[str, float] = field(default_factory=dict)  # relation words on (referent, landmark)
    totals: list[float | None] = field(default_factory=list)  # each segment's best total as the referent
    near: list[int] = field(default_factory=list)  # segments within ``margin`` of the best: the candidates
    relaxed: bool = False
    boxes: list[tuple[int, int, int, int]] = field(default_factory=list)
    fold: int | None = None
    ambiguous: bool = False
    question: str | None = None

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["demands"] = [p.demand for p in self.phrases]
        return out

    def summary(self) -> str:
        """The lines ``ground.py`` prints."""
        lines = [f"text: {self.text}", f"parse: {self.parse}"]
        if self.segment is None:
            lines.append("referent: none (no parse the scene can satisfy)")
        else:
            margin = "n/a" if self.margin is None else f"{self.margin:.3f}"
            lines.append(f"referent: segment {self.segment}, box {list(self.box or ())}, margin {margin}")
        for p in self.phrases:
            lines.append(f"  {'referent ' if p.referent else 'landmark '}{p.demand}; denotes {p.denotation}, "
                         f"classifiers pick {p.candidates}")  # fmt: skip
            if p.scores:
                lines.append("    scores: " + ", ".join(f"{k} {v:+.2f}" for k, v in p.scores.items()))
        if self.relation_scores:
            lines.append("  relation scores: " + ", ".join(f"{k} {v:+.2f}" for k, v in self.relation_scores.items()))
        if self.fold is not None:
            lines.append(f"model: fold {self.fold}")
        if self.question:
            lines.append(f"unsure: {self.question} (candidates {self.near})")
        return "\n".join(lines)


def _label(graph: EvalGraph, i: int) -> str:
    node = graph.nodes[i]
    if node.op == "cat":
        return str(node.pred)
    parts = [graph.nodes[c] for c in node.children]
    preds = [str(n.pred) for n in parts if n.op == "cat" and n.var == node.var]
    for n in parts:
        if n.op == "exists":
            preds += [r for r, _ in n.rels]
    return " ∧ ".join(preds) if preds else "anything"


def _free_kb(model: LSPModel, graph: EvalGraph, cat: np.ndarray, rel: np.ndarray) -> BoolKB:
    """Every instance true where its classifier fires: what the words say before any determiner."""
    import torch

    kb = BoolKB(cat.shape[1])
    for p in graph.categories:
        kb.categories[p] = torch.from_numpy(cat[model.grounding.cat_index[p]] > 0)
    for r in graph.relations:
        kb.relations[r] = torch.from_numpy(rel[model.grounding.rel_index[r]] > 0)
    return kb


def _phrase_nodes(graph: EvalGraph) -> list[int]:
    """The root and every marked node: the description's noun phrases."""
    return [graph.root, *(i for i in graph.marked if i != graph.root)]


def ground(model: LSPModel, features: SceneFeatures, text: str, margin: float = 1.0,
           boxes: list[tuple[int, int, int, int]] | None = None, solver: str = "highs") -> Grounding:  # fmt: skip
    """The model's reading of ``text`` on a scene (``margin``: below it the answer counts as unsure). ``solver``
    is the inference back end: predictions are the same with each, and HiGHS needs no compilation per new
    problem shape, which a page that grounds new sentences would otherwise pay on most requests."""
    if solver != model.solver.name:
        model = copy.copy(model)  # the same parameters and structures, another inference back end
        model.solver = make_solver(solver)
    text = " ".join(text.split())
    if not text:
        raise GroundingError("empty text: give a description, e.g. text=\"the red cube\"")
    tokens = tokenize(text)
    if not any(model.lexicon.lookup(t) for t in tokens):
        raise GroundingError(f"no known word in {text!r} (the model knows {len(model.lexicon.entries)} words)")
    boxes = boxes if boxes is not None else [tuple(int(v) for v in b) for b in features.boxes.tolist()]
    d = model.predict(tokens, features)
    out = Grounding(text, None, None, None, None, boxes=list(boxes))  # type: ignore[arg-type]
    if d is None:
        out.ambiguous, out.question = True, f"I cannot tell what \u201c{text}\u201d refers to here; which one is it?"
        return out
    graph = d.candidate.graph
    chosen = d.referents
    out.segment = int(chosen[0]) if len(chosen) == 1 else None
    out.box = tuple(boxes[out.segment]) if out.segment is not None and boxes else None  # type: ignore[assignment]
    out.parse, out.relaxed = str(d.candidate.parse.term), d.relaxed
    totals, _ = model.referent_totals(tokens, features, margin)
    out.totals = [float(t) if np.isfinite(t) else None for t in totals]
    finite = np.sort(totals[np.isfinite(totals)])[::-1]
    out.margin = float(finite[0] - finite[1]) if len(finite) >= 2 else None
    cat, rel = model.numpy_scores(features)
    free = evaluate(graph, _free_kb(model, graph, cat, rel)).values
    x = d.solution.x
    for i in _phrase_nodes(graph):
        den = np.flatnonzero(x[d.structure.node_vars[i]] > 0.5).tolist()  # type: ignore[index]
        node = graph.nodes[i]
        words = [graph.nodes[c].pred for c in (node.children if node.op != "cat" else ())
                 if graph.nodes[c].op == "cat" and graph.nodes[c].var == node.var]  # fmt: skip
        words = [node.pred] if node.op == "cat" else words
        scores = {str(w): float(cat[model.grounding.cat_index[str(w)], den[0]]) for w in words} if den else {}
        out.phrases.append(Phrase(_label(graph, i), node.mark, den, np.flatnonzero(free[i].numpy()).tolist(),
                                  i == graph.root, scores))  # fmt: skip
    out.landmarks = sorted({e for p in out.phrases if not p.referent for e in p.denotation})
    if out.segment is not None and out.landmarks:
        for r in graph.relations:
            out.relation_scores[r] = float(rel[model.grounding.rel_index[r], out.segment, out.landmarks[0]])
    if len(finite):
        out.near = [e for e, t in enumerate(totals) if np.isfinite(t) and t >= finite[0] - margin]
    out.ambiguous, out.question = _question(out)
    return out


def _question(g: Grounding) -> tuple[bool, str | None]:
    """Whether to ask, and what: several segments within the margin, or a referent its words fit nowhere."""
    if g.segment is None:
        return True, f"I cannot tell which object \u201c{g.text}\u201d means; which one is it?"
    if len(g.near) > 1:
        return True, f"I see {len(g.near)} objects that could be \u201c{g.text}\u201d; which one is it?"
    referent = next(p for p in g.phrases if p.referent)
    if not referent.candidates:
        return True, f"I am not sure anything here is \u201c{g.text}\u201d; which one is it?"
    return False, None


class Grounder:
    """``ground`` on a training run's scenes and on pictures, with the fold model that fits each."""

    def __init__(self, runs: RunModels, margin: float = 1.0, solver: str = "highs") -> None:
        self.runs = runs
        self.margin = margin
        self.solver = solver

    @classmethod
    def from_run(cls, run_dir: str | Path, solver: str = "highs", margin: float = 1.0) -> Grounder:
        return cls(RunModels(run_dir, solver), margin, solver)

    def ground(self, text: str, scene: str | None = None, image: str | Path | None = None, fold: int | None = None,
               depth: str | Path | None = None, intrinsics: dict | None = None) -> Grounding:  # fmt: skip
        """``text`` on a corpus scene (by the fold that held it out) or on a picture (by ``fold``, 0 when not
        given; ``depth`` and ``intrinsics`` for RGB-D)."""
        if (scene is None) == (image is None):
            raise RunRequestError("give a scene of the run's corpus (scene=S) or a picture (image=FILE)")
        if image is not None:
            _, p = self.runs.perceive_image(image, depth, intrinsics)
            index = 0 if fold is None else fold
        else:
            _, p = self.runs.scene(str(scene))
            index = self.runs.fold_for_scene(str(scene)) if fold is None else fold
        got = ground(self.runs.model(index), p.features, text, self.margin, [s.box for s in p.segments], self.solver)
        got.fold = index
        return got


def draw_grounding(picture: str | Path, grounding: Grounding, out: str | Path) -> None:
    """The picture with the referent's box green, the landmarks' blue and the other segments' grey, as PNG."""
    img = draw_boxes(read_image(Path(picture)), grounding.boxes,
                     [] if grounding.segment is None else [grounding.segment], grounding.landmarks)  # fmt: skip
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), img):
        raise InputError(f"{out}: cannot write the picture (a .png path in a writable folder?)")
