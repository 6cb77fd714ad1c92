"""The ILP of DESIGN.md for one parse on one scene, as a standard-form LP over [0, 1] variables.

Variables: one per category instance ``c(e)`` and relation instance ``r(e1,e2)`` the parse mentions (a
predicate used twice shares its variables), one per evaluation-graph node and segment ``d_n(e)``, and the
linearisation helpers (``w`` for existentials, ``u`` for conjunctions of relations, ``g`` for "a", slacks for
the soft reading). Constraints:

- intersection: ``d ≤ a``, ``d ≤ b``, ``d ≥ a + b − 1``
- existential: ``w ≤ r``, ``w ≤ d_m(e2)``, ``w ≥ r + d_m(e2) − 1``; ``d_n(e1) ≤ Σ_{e2} w``, ``d_n(e1) ≥ w``
- "the", literal: ``Σ_e d_n(e) = 1``; relational (under an existential): ``Σ_{e2} w(e1,e2) ≤ 1`` (each referent
  has at most one such landmark; at least one follows from ``d_n(e1) ≤ Σ w``); soft: ``Σ_e d_n(e) = 1 + s⁺ − s⁻``
  with ``ρ (s⁺ + s⁻)`` taken from the objective
- "a": a new set ``g ≤ f`` with ``Σ_e g(e) = 1`` replaces f upward
- a relation never holds between a segment and itself

Three problem kinds share the constraints: ``gold`` fixes the root to γ*; ``loss`` adds the Hamming loss
``Σ_e (1 − 2γ*(e)) d_root(e) + |γ*|`` to the objective; ``predict`` maximises (optionally with exactly one
predicted object). The structure depends only on the graph's shape, the number of segments, the kind and the
reading: predicates are slots, so problems of one shape on one scene size compile once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
import scipy.sparse as sp

from lsp_torch.semantics.graph import READINGS, EvalGraph

__all__ = ["ProblemKind", "LPStructure", "build_structure", "structure_key", "READINGS"]


class ProblemKind(StrEnum):
    GOLD = "gold"
    LOSS = "loss"
    PREDICT = "predict"


@dataclass
class LPStructure:
    """Minimise ``c·x`` s.t. ``A_ub x ≤ b_ub``, ``A_eq x = b_eq``, ``lb ≤ x ≤ ub`` (objective negated: the
    ILP maximises). ``cat_vars[s, e]`` / ``rel_vars[s, e1, e2]`` (−1 on the diagonal) / ``root_vars[e]`` index
    ``x``; ``gold_rows[e]`` indexes the equality rows whose right-hand side is γ*(e)."""

    key: tuple
    num_vars: int
    num_entities: int
    kind: ProblemKind
    cat_vars: np.ndarray
    rel_vars: np.ndarray
    root_vars: np.ndarray
    node_vars: list[np.ndarray]
    slack_vars: np.ndarray
    A_ub: sp.csc_matrix
    b_ub: np.ndarray
    A_eq: sp.csc_matrix
    b_eq: np.ndarray
    gold_rows: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    soft_penalty: float = 0.0
    cache: dict = field(default_factory=dict)  # solver back ends keep their compiled forms here

    @property
    def num_cat_slots(self) -> int:
        return int(self.cat_vars.shape[0])

    @property
    def num_rel_slots(self) -> int:
        return int(self.rel_vars.shape[0])

    def objective(self, cat_scores: np.ndarray, rel_scores: np.ndarray, gold: np.ndarray | None) -> np.ndarray:
        """The minimisation cost ``c`` for scores ``[S_c, E]``, ``[S_r, E, E]`` (and γ* for the loss)."""
        c = np.zeros(self.num_vars)
        if self.num_cat_slots:
            np.add.at(c, self.cat_vars.ravel(), -np.asarray(cat_scores, dtype=np.float64).ravel())
        if self.num_rel_slots:
            mask = self.rel_vars >= 0
            np.add.at(c, self.rel_vars[mask], -np.asarray(rel_scores, dtype=np.float64)[mask])
        if self.kind is ProblemKind.LOSS:
            assert gold is not None
            np.add.at(c, self.root_vars, -(1.0 - 2.0 * gold.astype(np.float64)))
        if self.slack_vars.size:
            c[self.slack_vars] += self.soft_penalty
        return c

    def rhs_eq(self, gold: np.ndarray | None) -> np.ndarray:
        b = self.b_eq.copy()
        if self.kind is ProblemKind.GOLD:
            assert gold is not None
            b[self.gold_rows] = gold.astype(np.float64)
        return b


def _canonical_graph(graph: EvalGraph) -> tuple[tuple, tuple[str, ...], tuple[str, ...]]:
    """The graph's shape with predicates replaced by slot numbers, and the slot order."""
    cats: list[str] = []
    rels: list[str] = []
    shape = []
    for n in graph.nodes:
        pred = None
        if n.op == "cat":
            assert n.pred is not None
            if n.pred not in cats:
                cats.append(n.pred)
            pred = cats.index(n.pred)
        rs = []
        for r, fwd in n.rels:
            if r not in rels:
                rels.append(r)
            rs.append((rels.index(r), fwd))
        shape.append((n.op, pred, n.children, tuple(rs), n.mark))
    return (tuple(shape), graph.root), tuple(cats), tuple(rels)


def structure_key(
    graph: EvalGraph, num_entities: int, kind: ProblemKind, reading: str, one_object: bool
) -> tuple[tuple, tuple[str, ...], tuple[str, ...]]:
    """``(key, category slots, relation slots)``: equal keys share one compiled LP."""
    shape, cats, rels = _canonical_graph(graph)
    return (shape, num_entities, ProblemKind(kind).value, reading, bool(one_object)), cats, rels


class _Rows:
    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []

    def add(self, terms: list[tuple[int, float]], rhs: float) -> int:
        r = len(self.rhs)
        for col, val in terms:
            self.rows.append(r)
            self.cols.append(col)
            self.vals.append(val)
        self.rhs.append(rhs)
        return r

    def matrix(self, n: int) -> tuple[sp.csc_matrix, np.ndarray]:
        m = sp.csc_matrix((self.vals, (self.rows, self.cols)), shape=(len(self.rhs), n))
        m.sum_duplicates()
        return m, np.asarray(self.rhs, dtype=np.float64)


class _Builder:
    """The variables and rows of one structure, added node by node in graph order (the order fixes the
    variables' indices, so a structure is the same whenever it is built)."""

    def __init__(self, graph: EvalGraph, E: int, cats: tuple[str, ...], rels: tuple[str, ...], reading: str) -> None:
        self.graph, self.E, self.cats, self.rels, self.reading = graph, E, cats, rels, reading
        self.count = 0
        self.lb: list[float] = []
        self.ub: list[float] = []
        self.ineq, self.eq = _Rows(), _Rows()
        self.node_vars: list[np.ndarray] = []
        self.slacks: list[int] = []
        self.cat_vars = self.new((len(cats), E))
        rel_vars = self.new((len(rels), E, E)) if rels else np.zeros((0, E, E), dtype=np.int64)
        for s in range(len(rels)):  # no relation between a segment and itself
            for e in range(E):
                self.eq.add([(int(rel_vars[s, e, e]), 1.0)], 0.0)
        if len(rels):
            rel_vars = rel_vars.copy()
            rel_vars[:, np.eye(E, dtype=bool)] = -1
        self.rel_vars = rel_vars
        #: Under the relational reading, "the" phrases under an existential: unique per referent, not overall.
        self.relational_children: set[int] = set()
        if reading == "relational":
            for n in graph.nodes:
                if n.op == "exists" and graph.nodes[n.children[0]].mark == "the":
                    self.relational_children.add(n.children[0])

    def new(self, shape: tuple[int, ...], lo: float = 0.0, hi: float = 1.0) -> np.ndarray:
        size = int(np.prod(shape))
        idx = np.arange(self.count, self.count + size).reshape(shape)
        self.count += size
        self.lb.extend([lo] * size)
        self.ub.extend([hi] * size)
        return idx

    def relation_var(self, n_rels: tuple[tuple[str, bool], ...], e1: int, e2: int, u_cache: dict) -> int:
        """The variable of ``e1 rel e2``; for several relations on one edge, their conjunction ``u``."""
        if len(n_rels) == 1:
            name, fwd = n_rels[0]
            s = self.rels.index(name)
            return int(self.rel_vars[s, e1, e2] if fwd else self.rel_vars[s, e2, e1])
        if (e1, e2) not in u_cache:
            parts = [self.relation_var((r,), e1, e2, {}) for r in n_rels]
            u = int(self.new((1,))[0])
            for p in parts:
                self.ineq.add([(u, 1.0), (p, -1.0)], 0.0)
            self.ineq.add([(p, 1.0) for p in parts] + [(u, -1.0)], len(parts) - 1.0)
            u_cache[(e1, e2)] = u
        return u_cache[(e1, e2)]

    def intersection(self, kids: list[np.ndarray]) -> np.ndarray:
        d = self.new((self.E,))
        for e in range(self.E):
            for k in kids:
                self.ineq.add([(int(d[e]), 1.0), (int(k[e]), -1.0)], 0.0)
            self.ineq.add([(int(k[e]), 1.0) for k in kids] + [(int(d[e]), -1.0)], len(kids) - 1.0)
        return d

    def existential(self, n_rels: tuple[tuple[str, bool], ...], child_index: int) -> np.ndarray:
        d = self.new((self.E,))
        child = self.node_vars[child_index]
        u_cache: dict = {}
        for e1 in range(self.E):
            ws = []
            for e2 in range(self.E):
                if e1 == e2:
                    continue
                r = self.relation_var(n_rels, e1, e2, u_cache)
                w = int(self.new((1,))[0])
                ws.append(w)
                self.ineq.add([(w, 1.0), (r, -1.0)], 0.0)
                self.ineq.add([(w, 1.0), (int(child[e2]), -1.0)], 0.0)
                self.ineq.add([(r, 1.0), (int(child[e2]), 1.0), (w, -1.0)], 1.0)
                self.ineq.add([(w, 1.0), (int(d[e1]), -1.0)], 0.0)
            self.ineq.add([(int(d[e1]), 1.0)] + [(w, -1.0) for w in ws], 0.0)
            if child_index in self.relational_children and ws:
                self.ineq.add([(w, 1.0) for w in ws], 1.0)
        return d

    def the(self, d: np.ndarray) -> None:
        """Exactly one segment (the soft reading: one, or pay ``ρ`` per segment off)."""
        if self.reading == "soft":
            s_plus, s_minus = (int(v) for v in self.new((2,), 0.0, float(self.E)))
            self.slacks.extend([s_plus, s_minus])
            self.eq.add([(int(v), 1.0) for v in d] + [(s_plus, -1.0), (s_minus, 1.0)], 1.0)
        else:
            self.eq.add([(int(v), 1.0) for v in d], 1.0)

    def a(self, d: np.ndarray) -> np.ndarray:
        """One segment ``g`` chosen from ``d``, which replaces it upward."""
        g = self.new((self.E,))
        for e in range(self.E):
            self.ineq.add([(int(g[e]), 1.0), (int(d[e]), -1.0)], 0.0)
        self.eq.add([(int(v), 1.0) for v in g], 1.0)
        return g

    def node(self, i: int) -> np.ndarray:
        n = self.graph.nodes[i]
        if n.op == "cat":
            d = self.cat_vars[self.cats.index(n.pred)]
        elif n.op == "all":
            d = self.new((self.E,), 1.0, 1.0)
        elif n.op == "and":
            d = self.intersection([self.node_vars[c] for c in n.children])
        elif n.op == "exists":
            d = self.existential(n.rels, n.children[0])
        else:
            raise ValueError(f"unknown node op {n.op!r}")
        if n.mark == "the" and i not in self.relational_children:
            self.the(d)
        elif n.mark == "a":
            d = self.a(d)
        return np.asarray(d)


def build_structure(
    graph: EvalGraph,
    num_entities: int,
    kind: ProblemKind | str,
    reading: str = "literal",
    one_object: bool = False,
    soft_penalty: float = 1.0,
) -> tuple[LPStructure, tuple[str, ...], tuple[str, ...]]:
    """Build the LP for ``graph`` on ``num_entities`` segments; also returns the predicate of each slot."""
    if reading not in READINGS:
        raise ValueError(f"reading must be one of {READINGS}, got {reading!r}")
    kind = ProblemKind(kind)
    key, cats, rels = structure_key(graph, num_entities, kind, reading, one_object)
    E = num_entities
    b = _Builder(graph, E, cats, rels, reading)
    for i in range(len(graph.nodes)):
        b.node_vars.append(b.node(i))
    root = b.node_vars[graph.root]
    gold_rows = np.zeros(0, dtype=np.int64)
    if kind is ProblemKind.GOLD:
        gold_rows = np.array([b.eq.add([(int(root[e]), 1.0)], 0.0) for e in range(E)], dtype=np.int64)
    elif one_object:
        b.eq.add([(int(v), 1.0) for v in root], 1.0)
    A_ub, b_ub = b.ineq.matrix(b.count)
    A_eq, b_eq = b.eq.matrix(b.count)
    structure = LPStructure(
        key=key,
        num_vars=b.count,
        num_entities=E,
        kind=kind,
        cat_vars=b.cat_vars,
        rel_vars=b.rel_vars,
        root_vars=np.asarray(root),
        node_vars=b.node_vars,
        slack_vars=np.asarray(b.slacks, dtype=np.int64),
        A_ub=A_ub,
        b_ub=b_ub,
        A_eq=A_eq,
        b_eq=b_eq,
        gold_rows=gold_rows,
        lb=np.asarray(b.lb),
        ub=np.asarray(b.ub),
        soft_penalty=soft_penalty,
    )
    return structure, cats, rels
