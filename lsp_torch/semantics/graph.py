"""Evaluation graphs: a reduced statement compiled into set operations (Fig. 2(c) of the seed paper).

A statement ``λx.φ`` whose body is a tree-shaped conjunctive query becomes a DAG of nodes, each computing a set
of entities for one variable: ``cat`` (a category predicate), ``all`` (every entity), ``and`` (intersection)
and ``exists`` (``{e1 | ∃e2. r(e1,e2) ∧ e2 ∈ child}``). Determiner presuppositions become marks on nodes.
Deterministic evaluation on a boolean knowledge base is a few tensor operations per node and returns the
denotation, the grounding of each noun phrase's variable and whether each presupposition holds.

Readings of ``the`` (``READINGS``, a model setting): ``literal`` (the marked set has exactly one element,
the paper's reading), ``relational`` (under an existential, every referent is related to exactly one
element of the marked set: "the ball on the cube" when there are two cubes) and ``soft`` (the literal
condition, which inference trades against scores at a penalty instead of enforcing: evaluated here as literal).
The ILP (``inference.ilp``) states the same conditions as constraints.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import torch

from lsp_torch.semantics.logic import E, Exists, Lam, Presup, Term, atom_parts, conjuncts, free_vars, simplify

__all__ = ["Node", "EvalGraph", "CompileError", "compile_graph", "BoolKB", "Evaluation", "evaluate",
           "evaluate_choices", "READINGS"]  # fmt: skip

READINGS = ("literal", "relational", "soft")


class CompileError(ValueError):
    """A logical form outside the tree-shaped conjunctive queries that evaluation graphs cover."""


@dataclass(frozen=True)
class Node:
    """One set-valued node; ``children`` index earlier nodes of the graph."""

    op: str  # "cat" | "all" | "and" | "exists"
    var: str
    pred: str | None = None  # the category of a "cat" node
    children: tuple[int, ...] = ()
    rels: tuple[tuple[str, bool], ...] = ()  # "exists": (relation, True when read r(parent, child))
    mark: str | None = None  # "the" | "a"


@dataclass(frozen=True)
class EvalGraph:
    """Nodes in topological order (children first) and the root."""

    nodes: tuple[Node, ...]
    root: int

    @property
    def categories(self) -> tuple[str, ...]:
        return tuple(sorted({n.pred for n in self.nodes if n.op == "cat" and n.pred is not None}))

    @property
    def relations(self) -> tuple[str, ...]:
        return tuple(sorted({r for n in self.nodes for r, _ in n.rels}))

    @property
    def marked(self) -> tuple[int, ...]:
        return tuple(i for i, n in enumerate(self.nodes) if n.mark is not None)

    def variables(self) -> tuple[str, ...]:
        """Variables from the root down, depth first."""
        order: list[str] = []

        def visit(i: int) -> None:
            n = self.nodes[i]
            if n.var not in order:
                order.append(n.var)
            for c in n.children:
                visit(c)

        visit(self.root)
        return tuple(order)

    def __str__(self) -> str:
        lines = []
        for i, n in enumerate(self.nodes):
            what = {"cat": f"{n.pred}", "all": "⊤", "and": "∧" + ",".join(map(str, n.children))}.get(n.op, "")
            if n.op == "exists":
                rel = ",".join(r if fwd else f"{r}ᵀ" for r, fwd in n.rels)
                what = f"∃ {rel} · {n.children[0]}"
            mark = f" [{n.mark}]" if n.mark else ""
            lines.append(f"{i}: {n.var} = {what}{mark}{'  (root)' if i == self.root else ''}")
        return "\n".join(lines)


class _Builder:
    def __init__(self) -> None:
        self.nodes: list[Node] = []

    def add(self, node: Node) -> int:
        self.nodes.append(node)
        return len(self.nodes) - 1

    def mark(self, index: int, kind: str) -> int:
        n = self.nodes[index]
        if n.mark is None:
            self.nodes[index] = Node(n.op, n.var, n.pred, n.children, n.rels, kind)
            return index
        return self.add(Node("and", n.var, children=(index,), mark=kind))

    def formula(self, var: str, parts: list[Term]) -> int:
        """The node computing ``{var | ∧ parts}``; existentials among ``parts`` are opened first."""
        flat: list[Term] = []
        stack = list(parts)
        while stack:
            part = stack.pop(0)
            if isinstance(part, Exists):
                if part.var.type != E:
                    raise CompileError(f"existential over {part.var} of type {part.var.type}")
                stack = list(conjuncts(part.body)) + stack
            else:
                flat.append(part)
        nodes: list[int] = []
        links: dict[str, list[tuple[str, bool]]] = {}
        rest: list[Term] = []
        for part in flat:
            atom = atom_parts(part)
            names = [getattr(a, "name", None) for a in atom[1]] if atom is not None else []
            if atom is not None and atom[0].arity == 1 and names == [var]:
                nodes.append(self.add(Node("cat", var, pred=atom[0].name)))
            elif isinstance(part, Presup) and part.var.name == var:
                inner = self.formula(var, list(conjuncts(part.body)))
                nodes.append(self.mark(inner, part.kind))
            elif atom is not None and atom[0].arity == 2 and var in names and len(set(names)) == 2:
                other = names[1] if names[0] == var else names[0]
                links.setdefault(other, []).append((atom[0].name, names[0] == var))  # type: ignore[arg-type]
            elif var in free_vars(part):
                raise CompileError(f"cannot compile {part} for variable {var}")
            else:
                rest.append(part)
        # Each linked variable takes the parts reachable from it without passing through var.
        for other, rels in links.items():
            reach, mine = {other}, []
            changed = True
            while changed:
                changed = False
                for part in list(rest):
                    fv = free_vars(part)
                    if fv & reach:
                        mine.append(part)
                        rest.remove(part)
                        if not fv <= reach:
                            reach |= fv
                            changed = True
            if set(links) & (reach - {other}):
                raise CompileError(f"variables linked to {var} are linked to each other: not a tree")
            child = self.formula(other, mine)
            nodes.append(self.add(Node("exists", var, children=(child,), rels=tuple(rels))))
        if rest:
            raise CompileError(f"{' ∧ '.join(map(str, rest))} is not connected to {var}")
        if not nodes:
            return self.add(Node("all", var))
        if len(nodes) == 1:
            return nodes[0]
        return self.add(Node("and", var, children=tuple(nodes)))


def compile_graph(term: Term) -> EvalGraph:
    """Compile a statement ``λx.φ`` (beta-reduced here) into its evaluation graph."""
    term = simplify(term)
    if not isinstance(term, Lam) or term.var.type != E:
        raise CompileError(f"a statement must be λx.φ with x an entity, got {term}")
    b = _Builder()
    root = b.formula(term.var.name, list(conjuncts(term.body)))
    return EvalGraph(tuple(b.nodes), root)


# ---------------------------------------------------------------- evaluation
@dataclass
class BoolKB:
    """A boolean knowledge base Γ over ``num_entities`` segments.

    ``categories[c]``: bool ``[E]``; ``relations[r]``: bool ``[E, E]`` (``[e1, e2]`` is r(e1, e2)).
    Predicates it does not hold are false everywhere.
    """

    num_entities: int
    categories: dict[str, torch.Tensor] = field(default_factory=dict)
    relations: dict[str, torch.Tensor] = field(default_factory=dict)

    def category(self, name: str) -> torch.Tensor:
        got = self.categories.get(name)
        return got if got is not None else torch.zeros(self.num_entities, dtype=torch.bool)

    def relation(self, name: str) -> torch.Tensor:
        got = self.relations.get(name)
        return got if got is not None else torch.zeros(self.num_entities, self.num_entities, dtype=torch.bool)


@dataclass(frozen=True)
class PresuppositionCheck:
    node: int
    kind: str
    holds: bool
    size: int  # elements of the marked set


@dataclass
class Evaluation:
    """The result of evaluating a graph on a knowledge base."""

    graph: EvalGraph
    values: list[torch.Tensor]  # bool [E] per node
    checks: tuple[PresuppositionCheck, ...]
    relation_matrices: dict[int, torch.Tensor]  # exists node -> bool [E, E] (parent, child)

    @property
    def denotation(self) -> torch.Tensor:
        return self.values[self.graph.root]

    @property
    def presuppositions_hold(self) -> bool:
        return all(c.holds for c in self.checks)

    def grounding(self) -> dict[str, torch.Tensor]:
        """Per variable, the entities that take part in some satisfying assignment of the root denotation."""
        ground: dict[int, torch.Tensor] = {self.graph.root: self.denotation.clone()}
        for i in reversed(range(len(self.graph.nodes))):
            if i not in ground:
                continue
            n = self.graph.nodes[i]
            for c in n.children:
                if n.op == "exists":
                    reach = (ground[i][:, None] & self.relation_matrices[i]).any(dim=0)
                    g = self.values[c] & reach
                else:
                    g = self.values[c] & ground[i]
                ground[c] = ground[c] | g if c in ground else g
        out: dict[str, torch.Tensor] = {}
        for i, g in ground.items():
            v = self.graph.nodes[i].var
            out[v] = out[v] & g if v in out else g
        return out

    def tuples(self) -> set[tuple[int, ...]]:
        """The grounding as tuples of entity indices, one position per variable of ``graph.variables()``."""
        variables = self.graph.variables()
        ground = self.grounding()
        edges: list[tuple[str, str, torch.Tensor]] = []
        for i, n in enumerate(self.graph.nodes):
            if n.op == "exists" and i in self.relation_matrices:
                edges.append((n.var, self.graph.nodes[n.children[0]].var, self.relation_matrices[i]))
        pools = [torch.nonzero(ground[v]).flatten().tolist() for v in variables]
        result = set()
        for combo in itertools.product(*pools):
            at = dict(zip(variables, combo, strict=True))
            if all(bool(m[at[a], at[b]]) for a, b, m in edges):
                result.add(tuple(combo))
        return result


def _relation_matrix(node: Node, kb: BoolKB) -> torch.Tensor:
    m = torch.ones(kb.num_entities, kb.num_entities, dtype=torch.bool)
    for name, forward in node.rels:
        r = kb.relation(name)
        m = m & (r if forward else r.T)
    return m


def evaluate(
    graph: EvalGraph, kb: BoolKB, reading: str = "literal", choice: dict[int, int] | None = None
) -> Evaluation:
    """Evaluate bottom-up. ``choice`` fixes the element an ``a`` node picks (else it keeps its whole set)."""
    if reading not in READINGS:
        raise ValueError(f"reading must be one of {READINGS}, got {reading!r}")
    choice = choice or {}
    values: list[torch.Tensor] = []
    checks: list[PresuppositionCheck] = []
    mats: dict[int, torch.Tensor] = {}
    relational_marks = set()
    relational_ok: dict[int, bool] = {}
    if reading == "relational":
        for n in graph.nodes:
            if n.op == "exists" and graph.nodes[n.children[0]].mark == "the":
                relational_marks.add(n.children[0])
    for i, n in enumerate(graph.nodes):
        if n.op == "cat":
            v = kb.category(n.pred or "")
        elif n.op == "all":
            v = torch.ones(kb.num_entities, dtype=torch.bool)
        elif n.op == "and":
            v = values[n.children[0]].clone()
            for c in n.children[1:]:
                v = v & values[c]
        elif n.op == "exists":
            mats[i] = _relation_matrix(n, kb)
            c = n.children[0]
            related = (mats[i] & values[c][None, :]).sum(dim=1)
            v = related > 0
            if c in relational_marks:
                relational_ok[c] = bool((related[v] == 1).all())
        else:
            raise ValueError(f"unknown node op {n.op!r}")
        if n.mark == "the" and i not in relational_marks:
            size = int(v.sum())
            checks.append(PresuppositionCheck(i, "the", size == 1, size))
        elif n.mark == "a":
            size = int(v.sum())
            checks.append(PresuppositionCheck(i, "a", size >= 1, size))
            if i in choice:
                pick = torch.zeros_like(v)
                pick[choice[i]] = True
                v = v & pick
        values.append(v)
    for m in sorted(relational_marks):
        checks.append(PresuppositionCheck(m, "the", relational_ok.get(m, True), int(values[m].sum())))
    return Evaluation(graph, values, tuple(checks), mats)


def evaluate_choices(graph: EvalGraph, kb: BoolKB, reading: str = "literal") -> list[Evaluation]:
    """One evaluation per way the ``a`` nodes can pick their element (one evaluation when there are none)."""
    base = evaluate(graph, kb, reading)
    a_nodes = [i for i, n in enumerate(graph.nodes) if n.mark == "a"]
    if not a_nodes:
        return [base]
    pools = [torch.nonzero(base.values[i]).flatten().tolist() or [None] for i in a_nodes]
    out = []
    for combo in itertools.product(*pools):
        picks = {i: e for i, e in zip(a_nodes, combo, strict=True) if e is not None}
        out.append(evaluate(graph, kb, reading, picks))
    return out
