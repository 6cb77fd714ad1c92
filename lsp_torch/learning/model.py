"""An LSP model: lexicon and parser, perceptual classifiers, parse scorer and the inference that joins them.

``predict`` finds the highest-scoring (parse, knowledge base, denotation) for an utterance on a scene, as
section VII-B does, optionally restricted to denotations of exactly one object.
"""

from __future__ import annotations

import heapq
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import torch

from lsp_torch.inference.ilp import LPStructure, ProblemKind, build_structure, structure_key
from lsp_torch.inference.solve import Solution, Solver, bounded_lp, box_bound, make_solver, with_referent
from lsp_torch.learning.knowledge_loss import KnowledgeLoss
from lsp_torch.learning.modules import Grounding, ParseScorer
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.ccg import RULES
from lsp_torch.semantics.chart import SKIP, ChartParser, Parse, entry_type
from lsp_torch.semantics.graph import CompileError, EvalGraph, Node, compile_graph
from lsp_torch.semantics.lexicon import Lexicon
from lsp_torch.semantics.tokens import Token

__all__ = ["ModelSettings", "InferenceStats", "Candidate", "Decision", "LSPModel", "UPOS", "strip_marks"]

#: Universal POS tags, for the ``skip:<tag>`` parse features.
UPOS = ("ADJ", "ADP", "ADV", "AUX", "CCONJ", "DET", "INTJ", "NOUN", "NUM", "PART", "PRON", "PROPN", "PUNCT",
        "SCONJ", "SYM", "VERB", "X")  # fmt: skip

#: Variables of the LP structures a model keeps compiled (least recently used dropped first). Each keeps its
#: solvers' workspaces, ~9 KB a variable once the exact fallbacks have run on it (Stars2); 15-object scenes reach
#: ~1,000 variables a structure and new parses bring new shapes every epoch. Dropping one costs only its
#: recompilation: every solve starts afresh, so answers do not depend on what was kept.
STRUCTURE_VARS_MAX = 200_000


@dataclass(frozen=True)
class ModelSettings:
    """What distinguishes model variants (``conf/model``, ``conf/parser``): determiners, their reading, search
    sizes (the defaults are conf's, held equal by a test)."""

    determiners: str = "lsp_det"  # "lsp" (λf.f) or "lsp_det" (presuppositions)
    reading: str = "literal"  # "literal" | "relational" | "soft"
    soft_penalty: float = 1.0
    one_object: bool = True  # predict denotations of exactly one object (section VII-B)
    k_train: int = 6
    k_test: int = 6
    beam: int = 12
    rules: tuple[str, ...] = ("forward_application", "backward_application")
    init_weights: dict[str, float] = field(default_factory=lambda: {SKIP: -1.0})


@dataclass
class InferenceStats:
    """What the solves of an epoch (or any run of decisions) came to: counted by ``decide`` and ``hinge_terms``,
    reported per epoch."""

    solves: int = 0
    integral: int = 0  # LP optima that were 0/1 already
    fallbacks: int = 0  # solves the exact branch and bound had to answer
    infeasible: int = 0
    solve_seconds: float = 0.0
    relaxed: int = 0  # decisions whose presuppositions no parse could meet, so they were dropped
    no_parse: int = 0  # training instances with no candidate parse
    gold_infeasible: int = 0  # training instances no candidate can explain
    pruned: int = 0  # candidates not made exact: their LP or box bound showed they could not be the best
    unrelaxed: int = 0  # of those, the ones whose box bound alone did (their LP never solved)

    def count(self, sol: Solution) -> None:
        self.solves += 1
        self.integral += int(sol.integral)
        self.fallbacks += int(sol.fallback)
        self.solve_seconds += sol.seconds
        self.infeasible += int(not sol.feasible)

    @property
    def integral_rate(self) -> float:
        return self.integral / max(self.solves, 1)


@dataclass
class Candidate:
    """A parse with its compiled evaluation graph."""

    parse: Parse
    graph: EvalGraph


@dataclass
class Decision:
    """The best (parse, knowledge base) for one problem kind, and how it was found."""

    candidate: Candidate
    solution: Solution
    structure: LPStructure
    cat_slots: tuple[str, ...]
    rel_slots: tuple[str, ...]
    total: float  # parse score + LP objective
    relaxed: bool = False  # presuppositions were dropped because no parse could meet them

    @property
    def denotation(self) -> np.ndarray:
        """Bool ``[E]``: the segments the root denotes (the solution is 0/1)."""
        return self.solution.root(self.structure) > 0.5

    @property
    def referents(self) -> list[int]:
        """The indices of the segments the root denotes."""
        return np.flatnonzero(self.denotation).tolist()


#: Relative margin by which a candidate's LP bound must fall short of the best exact total to be left unsolved
#: (the LP optimum is an interior point's, good to ~1e-8).
PRUNE_TOL = 1e-6


def _free_value(cat_slots: np.ndarray, rel_slots: np.ndarray) -> float:
    """What the mentioned predicates would score left to themselves (each instance true iff its score is
    positive): subtracted so that parses mentioning different predicates compare on the same knowledge base."""
    off = ~np.eye(rel_slots.shape[1], dtype=bool) if rel_slots.size else None
    free = float(np.clip(cat_slots, 0, None).sum())
    if off is not None:
        free += float((np.clip(rel_slots, 0, None) * off).sum())
    return free


def strip_marks(graph: EvalGraph) -> EvalGraph:
    """The graph without presupposition marks (the relaxation when no knowledge base can meet them)."""
    return EvalGraph(tuple(Node(n.op, n.var, n.pred, n.children, n.rels, None) for n in graph.nodes), graph.root)


class LSPModel:
    """f(γ, Γ, ℓ, t, z, d; θ) = f_prs + f_gnd + f_eval, with inference through the ILP's LP relaxation."""

    def __init__(
        self,
        lexicon: Lexicon,
        normalizer: FeatureNormalizer,
        d_cat: int,
        d_rel: int,
        settings: ModelSettings,
        solver: str | Solver = "lp",
        seed: int = 0,
        init_scale: float = 0.01,
    ) -> None:
        self.lexicon = lexicon
        self.settings = settings
        self.normalizer = normalizer
        self.parser = ChartParser(lexicon, rules=settings.rules, beam=settings.beam)
        gen = torch.Generator().manual_seed(seed)
        self.grounding = Grounding(sorted(lexicon.categories), sorted(lexicon.relations), d_cat, d_rel,
                                   init_scale=init_scale, generator=gen)  # fmt: skip
        self.parse_scorer = ParseScorer(self.parse_feature_names(lexicon, settings.rules), settings.init_weights)
        self.solver = make_solver(solver) if isinstance(solver, str) else solver
        self._structures: OrderedDict[tuple, LPStructure] = OrderedDict()
        self._structure_vars = 0
        self._parses: tuple[bytes, dict[tuple[Token, ...], tuple[int, list[tuple[int, Candidate]]]]] = (b"", {})

    # ------------------------------------------------------------ parts
    @staticmethod
    def parse_feature_names(lexicon: Lexicon, rules: tuple[str, ...]) -> list[str]:
        names = {SKIP} | {f"{SKIP}:{t}" for t in UPOS} | {f"rule:{r}" for r in RULES if r in rules}
        for table in (lexicon.entries, lexicon.by_lemma):
            for entries in table.values():
                for e in entries:
                    names.add(e.lex_feature)
                    names.add(entry_type(e))
        return sorted(names)

    def parameters(self) -> list[torch.nn.Parameter]:
        return list(self.grounding.parameters()) + list(self.parse_scorer.parameters())

    def l2_weights(self) -> list[torch.Tensor]:
        return self.grounding.weights() + [self.parse_scorer.weight]

    def l2_penalty(self, l2: float, relations: float | None = None) -> torch.Tensor:
        """``λ/2 ‖θ‖²``; with ``relations`` set, the relation classifiers' weights pay that λ instead (a relation is
        taught by few instances a batch, so one λ for all holds it near zero while nouns grow)."""
        rel = self.grounding.rel_weight
        others = sum((w**2).sum() for w in self.l2_weights() if w is not rel)
        return 0.5 * l2 * others + 0.5 * (l2 if relations is None else relations) * (rel**2).sum()

    def scene_scores(self, features: SceneFeatures) -> tuple[torch.Tensor, torch.Tensor]:
        """Instance scores ``[C, E]`` and ``[R, E, E]`` of every predicate on a scene (differentiable)."""
        cat, rel = self.normalizer(features)
        return self.grounding(cat, rel)

    def candidates(self, tokens: tuple[Token, ...], k: int) -> list[Candidate]:
        """The k best parses under the current parse weights that compile to evaluation graphs.

        Charts are kept while the parse weights stay as they are (an evaluation pass and the re-parse of the
        next epoch see the same weights; an utterance said twice is charted once); the k best are a prefix of
        the chart's ranking, so a smaller k is a slice of a larger one."""
        weights = self.parse_scorer.weight.detach().numpy().tobytes()
        snapshot, cache = self._parses
        if snapshot != weights:
            cache = {}
            self._parses = (weights, cache)
        got = cache.get(tokens)
        if got is None or got[0] < k:
            ranked = []
            for rank, p in enumerate(self.parser.parse(tokens, self.parse_scorer.weight_map(), k=k)):
                try:
                    ranked.append((rank, Candidate(p, compile_graph(p.term))))
                except CompileError:
                    continue
            got = (k, ranked)
            cache[tokens] = got
        return [c for rank, c in got[1] if rank < k]

    # ------------------------------------------------------------ inference
    def structure(
        self, graph: EvalGraph, num_entities: int, kind: ProblemKind, one_object: bool | None = None
    ) -> tuple[LPStructure, tuple, tuple]:
        s = self.settings
        one = (s.one_object if one_object is None else one_object) and kind is ProblemKind.PREDICT
        key, cats, rels = structure_key(graph, num_entities, kind, s.reading, one)
        full_key = (key, s.soft_penalty if s.reading == "soft" else None)
        got = self._structures.get(full_key)
        if got is None:
            got = build_structure(graph, num_entities, kind, s.reading, one, s.soft_penalty)[0]
            self._structures[full_key] = got
            self._structure_vars += got.num_vars
            while self._structure_vars > STRUCTURE_VARS_MAX and len(self._structures) > 1:
                self._structure_vars -= self._structures.popitem(last=False)[1].num_vars
        else:
            self._structures.move_to_end(full_key)
        return got, cats, rels

    def slot_scores(self, cats: tuple, rels: tuple, cat_np: np.ndarray, rel_np: np.ndarray) -> tuple:
        """The scores ``[S_c, E]``, ``[S_r, E, E]`` of a structure's slots."""
        ci = [self.grounding.cat_index[c] for c in cats]
        ri = [self.grounding.rel_index[r] for r in rels]
        E = cat_np.shape[1]
        return (cat_np[ci] if ci else np.zeros((0, E))), (rel_np[ri] if ri else np.zeros((0, E, E)))

    def decide(
        self,
        candidates: list[Candidate],
        parse_scores: np.ndarray,
        cat_np: np.ndarray,
        rel_np: np.ndarray,
        kind: ProblemKind,
        gold: np.ndarray | None,
        stats: InferenceStats | None = None,
        one_object: bool | None = None,
        knowledge: KnowledgeLoss | None = None,
    ) -> Decision | None:
        """The best candidate and knowledge base for one problem kind; presuppositions that no parse can meet
        are relaxed (and counted) rather than left to stall. ``knowledge`` adds disagreeing with the gold
        knowledge base to the loss (``total`` is then f + Δ without the root's Hamming loss's constant)."""
        for relax in (False, True):
            options = []
            for i, (cand, pscore) in enumerate(zip(candidates, parse_scores, strict=True)):
                graph = strip_marks(cand.graph) if relax else cand.graph
                if relax and not cand.graph.marked:
                    continue
                s, cats, rels = self.structure(graph, cat_np.shape[1], kind, one_object)
                cs, rs = self.slot_scores(cats, rels, cat_np, rel_np)
                const = 0.0
                if knowledge is not None:
                    cs, rs, const = knowledge.adjust(cats, rels, cs, rs)
                r = self.solver.pose(s, cs, rs, gold)
                offset = (float(pscore), _free_value(cs, rs), const)
                options.append([offset[0] + r.bound - offset[1] + offset[2], i, cand, graph, s, cats, rels, offset, r])
            # Best bound first: a posed candidate is relaxed when its box bound comes up, a relaxed one made exact
            # when its LP bound does. Once the best total found beats every bound left, the rest cannot win: their
            # LPs are never solved, or never made exact (the fallbacks of large scenes mostly live there). Each
            # candidate's exact total is a function of its problem alone, so the answer is the one solving all of
            # them would give (ties to the earlier candidate).
            best: Decision | None = None
            best_i = len(candidates)
            heapq.heapify(queue := [(-o[0], o[1], o) for o in options])
            while queue:
                _, i, option = heapq.heappop(queue)
                bound, _, cand, graph, s, cats, rels, (pscore, free, const), r = option
                if best is not None and bound < best.total - PRUNE_TOL * max(1.0, abs(best.total)):
                    if stats is not None:  # every bound left is lower still
                        for o in [option] + [q[2] for q in queue]:
                            stats.pruned += 1
                            stats.unrelaxed += int(not o[-1].solved)
                            stats.solve_seconds += o[-1].seconds
                    break
                if not r.solved:
                    option[-1] = r = self.solver.solve_relaxation(s, r)
                    if r.x is not None:
                        option[0] = pscore + r.bound - free + const
                        heapq.heappush(queue, (-option[0], i, option))
                        continue
                sol = self.solver.complete(s, r)
                if stats is not None:
                    stats.count(sol)
                if not sol.feasible:
                    continue
                total = pscore + sol.objective - free + const
                if best is None or total > best.total or (total == best.total and i < best_i):
                    best = Decision(replace(cand, graph=graph), sol, s, cats, rels, total, relaxed=relax)
                    best_i = i
            if best is not None:
                if relax and stats is not None:
                    stats.relaxed += 1
                if kind is ProblemKind.PREDICT:  # ties between optima broken the same way whatever came before
                    cs, rs = self.slot_scores(best.cat_slots, best.rel_slots, cat_np, rel_np)
                    best = replace(best, solution=self.solver.canonical(best.structure, cs, rs, best.solution))
                return best
        return None

    @torch.no_grad()
    def referent_totals(self, tokens: tuple[Token, ...], features: SceneFeatures,
                        within: float = float("inf")) -> tuple[np.ndarray, bool]:  # fmt: skip
        """``[E]``: for each segment, the best total (parse score plus knowledge base, as ``decide`` compares them)
        of any parse whose one referent is that segment (-inf where none can be), and whether presuppositions had
        to be dropped for any to be possible. Exact for the best two segments and for every segment within
        ``within`` of the best; where a parse's LP bound shows it cannot reach those, it is not solved, so other
        segments' totals may be lower than their best."""
        cands = self.candidates(tokens, self.settings.k_test)
        E = features.num_segments
        if not cands or E == 0:
            return np.full(E, -np.inf), False
        cat_np, rel_np = self.numpy_scores(features)
        pscores = self.parse_scorer([c.parse.features for c in cands]).numpy()
        for relax in (False, True):
            problems = []
            for cand, pscore in zip(cands, pscores, strict=True):
                if relax and not cand.graph.marked:
                    continue
                graph = strip_marks(cand.graph) if relax else cand.graph
                s, cats, rels = self.structure(graph, E, ProblemKind.PREDICT, True)
                cs, rs = self.slot_scores(cats, rels, cat_np, rel_np)
                c, b_eq = s.objective(cs, rs, None), s.rhs_eq(None)
                offset = float(pscore) - _free_value(cs, rs)
                problems.append((-(offset + box_bound(s, c, b_eq)), len(problems), False, offset, s, c, b_eq))
            # Highest bound first, the LP solved only when a parse's box bound comes up (as in ``decide``).
            heapq.heapify(problems)
            totals = np.full(E, -np.inf)
            while problems:
                neg_bound, i, solved, offset, s, c, b_eq = heapq.heappop(problems)
                if -neg_bound <= self._reach(totals, within):
                    break  # no later parse can change the best two or enter the band
                if not solved:
                    lp = bounded_lp(s, c, b_eq)
                    if lp is not None:
                        heapq.heappush(problems, (-(offset - float(c @ lp)), i, True, offset, s, c, b_eq))
                    continue
                for e in range(E):
                    need = max(totals[e], self._reach(totals, within))  # what this parse must beat for e
                    x = with_referent(s, c, b_eq, e, offset - need if np.isfinite(need) else None)
                    if x is not None:
                        totals[e] = max(totals[e], offset - float(c @ x))
            if np.isfinite(totals).any():
                return totals, relax
        return totals, True

    @staticmethod
    def _reach(totals: np.ndarray, within: float) -> float:
        """The total a parse must exceed to matter: the second best, and the band below the best."""
        top = np.sort(totals)[::-1]
        second = top[1] if len(top) > 1 else -np.inf
        return float(min(second, top[0] - within)) if np.isfinite(top[0]) else -np.inf

    def score_decision(
        self, d: Decision, parse_score: torch.Tensor, cat: torch.Tensor, rel: torch.Tensor
    ) -> torch.Tensor:
        """f(ℓ, t, z, Γ) of a decision as a torch expression of the parameters (for the subgradient).

        Up to a constant shared by all decisions on the scene: ``f_gnd`` sums over every predicate, and a
        predicate the parse does not mention is set to its own best (true where its score is positive), so each
        mentioned instance counts as ``s·x − max(0, s)``.
        """
        ci = [self.grounding.cat_index[c] for c in d.cat_slots]
        ri = [self.grounding.rel_index[r] for r in d.rel_slots]
        total = parse_score
        if ci:
            x = torch.as_tensor(d.solution.categories(d.structure), dtype=cat.dtype)
            total = total + (cat[ci] * x - torch.relu(cat[ci])).sum()
        if ri:
            x = torch.as_tensor(d.solution.relations(d.structure), dtype=rel.dtype)
            off = ~torch.eye(rel.shape[1], dtype=torch.bool)
            total = total + ((rel[ri] * x - torch.relu(rel[ri])) * off).sum()
        return total

    @torch.no_grad()
    def predict(
        self,
        tokens: tuple[Token, ...],
        features: SceneFeatures,
        stats: InferenceStats | None = None,
        one_object: bool | None = None,
        scores: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Decision | None:
        """The highest-scoring denotation for an utterance on a scene (None when nothing parses).

        ``one_object`` overrides the setting (generation asks for whole denotations); ``scores`` are the scene's
        instance scores when the caller has them already (many utterances on one scene)."""
        cands = self.candidates(tokens, self.settings.k_test)
        if not cands or features.num_segments == 0:
            return None
        cat_np, rel_np = scores if scores is not None else self.numpy_scores(features)
        pscores = self.parse_scorer([c.parse.features for c in cands]).numpy()
        return self.decide(cands, pscores, cat_np, rel_np, ProblemKind.PREDICT, None, stats, one_object)

    @torch.no_grad()
    def numpy_scores(self, features: SceneFeatures) -> tuple[np.ndarray, np.ndarray]:
        """``scene_scores`` as float64 arrays, for inference."""
        cat, rel = self.scene_scores(features)
        return cat.numpy().astype(np.float64), rel.numpy().astype(np.float64)

    # ------------------------------------------------------------ persistence
    def state_dict(self) -> dict[str, Any]:
        return {
            "grounding": self.grounding.state_dict(),
            "grounding_vocab": {"categories": self.grounding.categories, "relations": self.grounding.relations},
            "parse_scorer": self.parse_scorer.state_dict(),
            "parse_features": self.parse_scorer.features,
            "normalizer": self.normalizer.state_dict(),
            "lexicon": self.lexicon.to_json(),
            "settings": self.settings.__dict__ | {"rules": list(self.settings.rules)},
        }

    @classmethod
    def from_state_dict(cls, d: dict[str, Any], solver: str = "lp") -> LSPModel:
        settings = ModelSettings(**(d["settings"] | {"rules": tuple(d["settings"]["rules"])}))
        norm = FeatureNormalizer.from_state_dict(d["normalizer"])
        lex = Lexicon.from_json(d["lexicon"])
        model = cls(lex, norm, int(norm.cat_mean.shape[0]), int(norm.rel_mean.shape[0]), settings, solver)
        model.grounding.load_state_dict(d["grounding"])
        model.parse_scorer = ParseScorer(d["parse_features"])
        model.parse_scorer.load_state_dict(d["parse_scorer"])
        return model
