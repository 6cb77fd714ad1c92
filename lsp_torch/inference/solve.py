"""Solving the LP relaxation of the inference ILP, with an integrality check and an exact fallback.

Back ends (``conf/solver``):

- ``lp`` (default): each LP structure is put once into Clarabel's conic form (the form cvxpy compiles it to,
  built from the structure's matrices); a solve updates the costs and γ* in Clarabel's solver object, kept per
  structure, and re-solves.
- ``cvxpy``: the same problem as a cvxpy model, re-solved through cvxpy's DPP path (scores and γ* as
  parameters; the modelling reference the tests hold ``lp`` to).
- ``highs``: the same LP with HiGHS (vertex solutions), through highspy; the speed floor in the benchmark.
- ``milp``: the exact ILP with HiGHS's branch and bound (scipy.optimize.milp).
- ``naive``: a new cvxpy problem per solve (the benchmark's baseline).

An LP answer is rounded; it counts as integral when rounding moved nothing, and the rounded point is kept when it
is feasible and as good as the LP optimum. An interior-point answer on a face of optima (ties) is fractional
where a vertex need not be, so simplex (HiGHS) is asked next; only then does the exact MILP answer
(``fallback``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import clarabel
import cvxpy as cp
import highspy
import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, milp

from lsp_torch.inference.ilp import LPStructure, ProblemKind

__all__ = ["Solution", "Relaxation", "Solver", "SOLVERS", "make_solver", "canonical", "with_referent", "bounded_lp",
           "box_bound"]

INTEGRALITY_TOL = 1e-4
FEASIBILITY_TOL = 1e-6


@dataclass
class Solution:
    """One solve: status, the maximised objective (scores, plus the loss for loss-augmented problems), the 0/1
    assignment, whether the LP optimum was integral, whether the MILP had to answer, and the time taken."""

    status: str  # "optimal" | "infeasible"
    objective: float
    x: np.ndarray | None
    integral: bool
    fallback: bool
    seconds: float

    @property
    def feasible(self) -> bool:
        return self.status == "optimal"

    def categories(self, s: LPStructure) -> np.ndarray:
        """``[S_c, E]`` 0/1 category instances."""
        assert self.x is not None
        return self.x[s.cat_vars]

    def relations(self, s: LPStructure) -> np.ndarray:
        """``[S_r, E, E]`` 0/1 relation instances (0 on the diagonal)."""
        assert self.x is not None
        out = np.zeros(s.rel_vars.shape)
        mask = s.rel_vars >= 0
        out[mask] = self.x[s.rel_vars[mask]]
        return out

    def root(self, s: LPStructure) -> np.ndarray:
        assert self.x is not None
        return self.x[s.root_vars]


@dataclass
class Relaxation:
    """A problem's LP relaxation, posed (``Solver.pose``) or solved (``Solver.relax``): cost, equality
    right-hand side, the loss's constant, the LP answer (None: infeasible or not solved yet), the time taken,
    the best the objective could reach within the variables' bounds alone, and whether the LP was solved."""

    c: np.ndarray
    b_eq: np.ndarray
    const: float
    x: np.ndarray | None
    seconds: float
    box: float = float("inf")
    solved: bool = True

    @property
    def bound(self) -> float:
        """An upper bound on the maximised ILP objective: the LP optimum once solved (−inf when even the
        relaxation is infeasible), before that the box bound."""
        if not self.solved:
            return self.box
        return float("-inf") if self.x is None else float(-(self.c @ self.x)) + self.const


def box_bound(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, const: float = 0.0,
               rows: list[tuple[int, np.ndarray]] | None = None) -> float:  # fmt: skip
    """A bound on ``max −c·x + const`` that no constraint can raise, at no solve's cost: each variable at its
    better bound, except that the variables of an equality row ``Σ x = 1`` (a determiner's one referent) share
    one unit, so together they gain at most their best one (``rows``: those rows; the structure's by default)."""
    gain = np.zeros_like(c)
    np.negative(c * s.ub, out=gain, where=c < 0)
    np.negative(c * s.lb, out=gain, where=c > 0)
    total = float(gain.sum()) + const
    for row, vars_ in _unit_rows(s) if rows is None else rows:
        if b_eq[row] == 1.0:
            total += float(np.max(-c[vars_])) - float(gain[vars_].sum())
        elif b_eq[row] == 0.0:
            total -= float(gain[vars_].sum())
    return total


def _unit_rows(s: LPStructure) -> list[tuple[int, np.ndarray]]:
    """Equality rows ``Σ_{j∈S} x_j = b`` over 0/1-bounded variables with unit coefficients, pairwise disjoint
    (the first of overlapping rows kept): (row, S). Kept in the structure's cache."""
    got = s.cache.get("unit_rows")
    if got is None:
        got, taken = [], np.zeros(s.num_vars, dtype=bool)
        a = s.A_eq.tocsr()
        for row in range(a.shape[0]):
            vars_, coef = a.indices[a.indptr[row]:a.indptr[row + 1]], a.data[a.indptr[row]:a.indptr[row + 1]]
            if (len(vars_) and (coef == 1.0).all() and not taken[vars_].any()
                    and (s.lb[vars_] == 0).all() and (s.ub[vars_] == 1).all()):  # fmt: skip
                got.append((row, vars_.copy()))
                taken[vars_] = True
        s.cache["unit_rows"] = got
    return got


def _feasible(s: LPStructure, x: np.ndarray, b_eq: np.ndarray) -> bool:
    if s.A_ub.shape[0] and (s.A_ub @ x - s.b_ub).max() > FEASIBILITY_TOL:
        return False
    if s.A_eq.shape[0] and np.abs(s.A_eq @ x - b_eq).max() > FEASIBILITY_TOL:
        return False
    return bool((x >= s.lb - FEASIBILITY_TOL).all() and (x <= s.ub + FEASIBILITY_TOL).all())


class Solver:
    """Base: subclasses give ``_lp`` (minimise c·x, returns x or None when infeasible)."""

    name = "base"
    exact = False

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        raise NotImplementedError

    def solve(
        self,
        s: LPStructure,
        cat_scores: np.ndarray,
        rel_scores: np.ndarray,
        gold: np.ndarray | None = None,
    ) -> Solution:
        """Maximise the ILP objective for these scores (``[S_c, E]``, ``[S_r, E, E]``) and γ* (bool ``[E]``)."""
        return self.complete(s, self.relax(s, cat_scores, rel_scores, gold))

    def relax(
        self,
        s: LPStructure,
        cat_scores: np.ndarray,
        rel_scores: np.ndarray,
        gold: np.ndarray | None = None,
    ) -> Relaxation:
        """The LP relaxation of ``solve``'s problem: its ``bound`` is at least the ILP's optimum, so a caller
        comparing several problems can leave unsolved those whose bound cannot win (``complete`` the rest)."""
        return self.solve_relaxation(s, self.pose(s, cat_scores, rel_scores, gold))

    def pose(
        self,
        s: LPStructure,
        cat_scores: np.ndarray,
        rel_scores: np.ndarray,
        gold: np.ndarray | None = None,
    ) -> Relaxation:
        """``relax``'s problem set up but not solved: its ``bound`` is the box bound, so a caller comparing
        several problems can leave even the LP unsolved where that bound cannot win (``solve_relaxation``)."""
        if s.kind is not ProblemKind.PREDICT and gold is None:
            raise ValueError(f"a {s.kind.value} problem needs the gold denotation")
        if gold is not None and gold.shape != (s.num_entities,):
            raise ValueError(f"gold has shape {gold.shape}, expected ({s.num_entities},)")
        t0 = time.perf_counter()
        c = s.objective(cat_scores, rel_scores, gold)
        b_eq = s.rhs_eq(gold)
        const = float(gold.sum()) if s.kind is ProblemKind.LOSS and gold is not None else 0.0
        box = box_bound(s, c, b_eq, const)
        return Relaxation(c, b_eq, const, None, time.perf_counter() - t0, box, solved=False)

    def solve_relaxation(self, s: LPStructure, r: Relaxation) -> Relaxation:
        """``r`` with its LP solved (itself when it was)."""
        if r.solved:
            return r
        t0 = time.perf_counter()
        x = self._lp(s, r.c, r.b_eq)
        return replace(r, x=x, solved=True, seconds=r.seconds + time.perf_counter() - t0)

    def complete(self, s: LPStructure, r: Relaxation) -> Solution:
        """The exact 0/1 optimum from its relaxation ``r`` (solved first if only posed): the rounded LP answer
        where it is one, else a vertex re-solve, else the branch and bound."""
        r = self.solve_relaxation(s, r)
        t0 = time.perf_counter() - r.seconds
        c, b_eq, const, x = r.c, r.b_eq, r.const, r.x
        if x is None:
            return Solution("infeasible", float("-inf"), None, False, False, time.perf_counter() - t0)
        if self.exact:
            xr = np.round(x)
            return Solution("optimal", float(-(c @ xr)) + const, xr, True, False, time.perf_counter() - t0)
        xr = np.round(x)
        integral = bool(np.abs(x - xr).max() < INTEGRALITY_TOL) and _feasible(s, xr, b_eq)
        fallback = False
        if not integral and not (_feasible(s, xr, b_eq) and c @ xr <= c @ x + 1e-6) and self.name != "highs":
            # An interior point on a face of optima is fractional where a vertex may not be: ask simplex first.
            xv = _VERTEX._lp(s, c, b_eq)
            if xv is not None:
                xr = np.round(xv)
        if not integral and not (_feasible(s, xr, b_eq) and c @ xr <= c @ x + 1e-6):
            exact = _branch_and_bound(s, c, b_eq)
            fallback = True
            if exact is None:  # cannot happen when the LP was feasible and bounded, but never trust a tolerance
                return Solution("infeasible", float("-inf"), None, False, True, time.perf_counter() - t0)
            xr = exact
        return Solution("optimal", float(-(c @ xr)) + const, xr, integral, fallback, time.perf_counter() - t0)

    def canonical(self, s: LPStructure, cat_scores: np.ndarray, rel_scores: np.ndarray, sol: Solution,
                  gold: np.ndarray | None = None) -> Solution:  # fmt: skip
        """``sol`` with the canonical root denotation among the optima (``canonical``); a prediction made this
        way is the same whatever was solved before and whichever back end solved it."""
        if not sol.feasible or sol.x is None:
            return sol
        t0 = time.perf_counter()
        c = s.objective(cat_scores, rel_scores, gold)
        x = canonical(s, c, s.rhs_eq(gold), sol.x)
        if x is sol.x:
            return replace(sol, seconds=sol.seconds + time.perf_counter() - t0)
        const = sol.objective + float(c @ sol.x)
        return replace(sol, objective=float(-(c @ x)) + const, x=x, seconds=sol.seconds + time.perf_counter() - t0)


def _milp(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, lb: np.ndarray | None = None,
          ub: np.ndarray | None = None) -> np.ndarray | None:  # fmt: skip
    """The exact ILP (within bounds ``lb``, ``ub``; the structure's own by default) by HiGHS's branch and
    bound, on a model kept per structure (costs and bounds changed).

    Without presolve and with no relative gap: on these problems HiGHS's presolve is most of a MIP solve (on 50
    captured from Stars2 training, median 0.58 s with it, 0.15 s without, all closed at the root), but a few
    problems take far longer without it, so a solve that needs more than ``MIP_MAX_NODES`` nodes is done again
    with presolve (a node count, not seconds: the answer must not depend on the machine's load)."""
    fresh = "milp_model" not in s.cache
    h = _cached_highs(s, "milp_model")
    cols = np.arange(s.num_vars, dtype=np.int32)
    if fresh:
        h.changeColsIntegrality(s.num_vars, cols, np.full(s.num_vars, highspy.HighsVarType.kInteger))
        h.setOptionValue("presolve", "off")
        h.setOptionValue("mip_rel_gap", 0.0)
        h.setOptionValue("mip_max_nodes", MIP_MAX_NODES)
    lb = s.lb.astype(np.float64) if lb is None else lb
    ub = s.ub.astype(np.float64) if ub is None else ub
    h.changeColsBounds(s.num_vars, cols, lb, ub)
    _highs_set(h, s, c, b_eq)
    status, x = _highs_solve(h)
    if status == "unknown":
        x = _milp_scipy(s, c, b_eq, lb, ub)
    return None if x is None else np.round(x)


def canonical(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Among the optimal 0/1 solutions, one whose root denotation is the lexicographically greatest (with one
    object: the lowest-index optimal entity), so that a prediction does not depend on which optimum a solver
    or its warm start happened to reach. Where ``x`` already has an entity it stays; elsewhere an LP bound rules
    the entity out, and only a real tie costs an exact solve."""
    best = float(c @ x)
    tol = 1e-7 * max(1.0, abs(best))
    lb, ub = s.lb.astype(np.float64).copy(), s.ub.astype(np.float64).copy()
    for v in s.root_vars:
        if x[v] > 0.5:
            lb[v] = 1.0
            continue
        lb[v] = 1.0
        bound = bounded_lp(s, c, b_eq, lb, ub)
        if bound is not None and float(c @ bound) <= best + 10 * tol:
            exact = _branch_and_bound(s, c, b_eq, lb, ub)
            if exact is not None and float(c @ exact) <= best + tol:
                x = exact
                continue
        lb[v], ub[v] = 0.0, 0.0
    return x


def with_referent(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, entity: int,
                  below: float | None = None) -> np.ndarray | None:  # fmt: skip
    """The exact optimum among the 0/1 solutions whose root holds ``entity``; None when none is feasible, or
    (with ``below``) when even the LP relaxation cannot bring ``c·x`` under ``below``. An integral LP answer is
    the optimum; only a fractional one costs a branch and bound."""
    lb, ub = s.lb.astype(np.float64).copy(), s.ub.astype(np.float64).copy()
    lb[s.root_vars[entity]] = 1.0
    x = bounded_lp(s, c, b_eq, lb, ub)
    if x is None or (below is not None and float(c @ x) >= below):
        return None
    xr = np.round(x)
    if np.abs(x - xr).max() < INTEGRALITY_TOL and _feasible(s, xr, b_eq):
        return xr
    return _branch_and_bound(s, c, b_eq, lb, ub)


def bounded_lp(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, lb: np.ndarray | None = None,
               ub: np.ndarray | None = None) -> np.ndarray | None:  # fmt: skip
    """The LP optimum with these variable bounds (the structure's own by default): a bound on what the ILP can
    reach there."""
    lb = s.lb.astype(np.float64) if lb is None else lb
    ub = s.ub.astype(np.float64) if ub is None else ub
    h = _cached_highs(s, "bound_model")
    _highs_set(h, s, c, b_eq)
    h.changeColsBounds(s.num_vars, np.arange(s.num_vars, dtype=np.int32), lb, ub)
    return _highs_solve(h)[1]


def _cached_highs(s: LPStructure, name: str) -> highspy.Highs:
    """A HiGHS model of the structure kept in its cache, with no basis or solution left from earlier solves
    (so each answer is a function of the problem alone)."""
    h = s.cache.get(name)
    if h is None:
        h = _highs_model(s)
        s.cache[name] = h
    h.clearSolver()
    return h


BNB_MAX_NODES = 500
#: Nodes of HiGHS's MIP search without presolve before the problem is solved again with it (``_milp``).
MIP_MAX_NODES = 10
#: Work (nodes times variables) of depth-first search before HiGHS's MIP solver takes over: on large relaxations
#: (hundreds of relation pairs, ~1 ms a node at ~1000 variables) its cuts usually close the problem at the root
#: faster than more nodes would. Counted in work, not seconds, so that which solver answers (and so which of
#: several optima a training step sees) does not depend on the machine or its load.
BNB_MAX_WORK = 50_000


def _branch_and_bound(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, lb0: np.ndarray | None = None,
                      ub0: np.ndarray | None = None) -> np.ndarray | None:  # fmt: skip
    """The exact ILP (within bounds ``lb0``, ``ub0``; the structure's own by default) by depth-first branch and
    bound over HiGHS simplex solves, each warm-started from the previous node of the same search.

    These ILPs have tens of binaries and an LP bound that is almost always tight, yet HiGHS's MIP solver spends
    about 9 ms of set-up on each, even when it closes at the root; a warm-started simplex re-solve costs ~0.1 ms.
    Beyond ``BNB_MAX_NODES`` nodes or ``BNB_MAX_WORK`` the MIP solver answers."""
    fresh = "bnb_model" not in s.cache
    h = _cached_highs(s, "bnb_model")
    if fresh:
        h.setOptionValue("presolve", "off")  # warm starts from the last basis need the model as it is
    cols = np.arange(s.num_vars, dtype=np.int32)
    decisions = np.r_[s.cat_vars.ravel(), s.rel_vars[s.rel_vars >= 0]].astype(np.int64)
    _highs_set(h, s, c, b_eq)
    best_x, best_val = None, np.inf
    lb0 = s.lb.astype(np.float64) if lb0 is None else lb0
    ub0 = s.ub.astype(np.float64) if ub0 is None else ub0
    stack = [(lb0, ub0)]
    nodes = 0
    try:
        while stack:
            nodes += 1
            if nodes > BNB_MAX_NODES or (nodes > 1 and nodes * s.num_vars > BNB_MAX_WORK):
                return _milp(s, c, b_eq, lb0, ub0)
            lb, ub = stack.pop()
            h.changeColsBounds(s.num_vars, cols, lb, ub)
            status, x = _highs_solve(h)
            if status == "unknown":
                return _milp(s, c, b_eq, lb0, ub0)
            if x is None:
                continue
            val = float(c @ x)
            if val >= best_val - 1e-9:
                continue
            frac = np.abs(x - np.round(x))
            j = int(frac.argmax())
            if frac[j] >= INTEGRALITY_TOL and (frac[decisions] >= INTEGRALITY_TOL).any():
                j = int(decisions[frac[decisions].argmax()])  # the other variables follow from these
            if frac[j] < INTEGRALITY_TOL:
                xr = np.round(x)
                if _feasible(s, xr, b_eq):
                    best_x, best_val = xr, float(c @ xr)
                continue
            down_ub, up_lb = ub.copy(), lb.copy()
            down_ub[j], up_lb[j] = 0.0, 1.0
            near, far = ((lb, down_ub), (up_lb, ub)) if x[j] < 0.5 else ((up_lb, ub), (lb, down_ub))
            stack += [far, near]  # the side the LP leans to is explored first
    finally:
        h.changeColsBounds(s.num_vars, cols, s.lb.astype(np.float64), s.ub.astype(np.float64))
    return best_x


def _milp_scipy(s: LPStructure, c: np.ndarray, b_eq: np.ndarray, lb: np.ndarray | None = None,
                ub: np.ndarray | None = None) -> np.ndarray | None:  # fmt: skip
    """The same through scipy.optimize.milp (a new model per call, with presolve): the reference in tests, and
    ``_milp``'s second try."""
    cons = []
    if s.A_ub.shape[0]:
        cons.append(LinearConstraint(s.A_ub, -np.inf, s.b_ub))
    if s.A_eq.shape[0]:
        cons.append(LinearConstraint(s.A_eq, b_eq, b_eq))
    bounds = Bounds(s.lb if lb is None else lb, s.ub if ub is None else ub)
    res = milp(c, integrality=np.ones(s.num_vars), bounds=bounds, constraints=cons, options={"mip_rel_gap": 0.0})
    return np.round(res.x) if res.status == 0 and res.x is not None else None


def _highs_model(s: LPStructure) -> highspy.Highs:
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    a = sp.vstack([s.A_ub, s.A_eq]).tocsc()
    lp = highspy.HighsLp()
    lp.num_col_ = s.num_vars
    lp.num_row_ = a.shape[0]
    lp.col_cost_ = np.zeros(s.num_vars)
    lp.col_lower_ = s.lb
    lp.col_upper_ = s.ub
    lp.row_lower_ = np.r_[np.full(s.A_ub.shape[0], -highspy.kHighsInf), s.b_eq]
    lp.row_upper_ = np.r_[s.b_ub, s.b_eq]
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = a.indptr
    lp.a_matrix_.index_ = a.indices
    lp.a_matrix_.value_ = a.data
    h.passModel(lp)
    return h


def _highs_set(h: highspy.Highs, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> None:
    h.changeColsCost(s.num_vars, np.arange(s.num_vars, dtype=np.int32), c)
    if s.A_eq.shape[0]:
        rows = np.arange(s.A_ub.shape[0], s.A_ub.shape[0] + s.A_eq.shape[0], dtype=np.int32)
        h.changeRowsBounds(len(rows), rows, b_eq, b_eq)


def _highs_solve(h: highspy.Highs) -> tuple[str, np.ndarray | None]:
    """Run and read back: ("optimal", x), ("infeasible", None) or ("unknown", None)."""
    h.run()
    status = h.getModelStatus()
    if status == highspy.HighsModelStatus.kOptimal:
        return "optimal", np.asarray(h.getSolution().col_value)
    if status in (highspy.HighsModelStatus.kInfeasible, highspy.HighsModelStatus.kUnboundedOrInfeasible):
        return "infeasible", None
    return "unknown", None


def _highs_run(h: highspy.Highs, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
    _highs_set(h, s, c, b_eq)
    status, x = _highs_solve(h)
    return _milp_scipy(s, c, b_eq) if status == "unknown" else x


class MilpSolver(Solver):
    name = "milp"
    exact = True

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        return _milp(s, c, b_eq)


def _cvxpy_problem(s: LPStructure) -> tuple[cp.Problem, cp.Variable, cp.Parameter, cp.Parameter]:
    x = cp.Variable(s.num_vars)
    c = cp.Parameter(s.num_vars)
    b = cp.Parameter(s.A_eq.shape[0]) if s.A_eq.shape[0] else None
    cons = [x >= s.lb, x <= s.ub]
    if s.A_ub.shape[0]:
        cons.append(s.A_ub @ x <= s.b_ub)
    if b is not None:
        cons.append(s.A_eq @ x == b)
    prob = cp.Problem(cp.Minimize(c @ x), cons)
    if not prob.is_dcp(dpp=True):
        raise RuntimeError("the LP is not DPP: parameters would force recompilation")
    return prob, x, c, b  # type: ignore[return-value]


class ClarabelSolver(Solver):
    """cvxpy compiles each structure once; Clarabel re-solves the compiled matrices with new values."""

    name = "lp"

    def __init__(self, max_iter: int = 200, tol: float = 1e-8) -> None:
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False  # keeps data updates allowed
        self.settings.max_iter = max_iter
        self.settings.tol_gap_abs = self.settings.tol_gap_rel = tol
        self.settings.tol_feas = tol

    def _compiled(self, s: LPStructure) -> dict:
        """Once per structure: its LP in Clarabel's conic form, ``A x + slack = b`` with the equalities in the
        zero cone and ``A_ub x ≤ b_ub``, ``x ≤ ub``, ``−x ≤ −lb`` in the nonnegative cone (the form cvxpy
        compiles this problem to; building it from the matrices directly costs a fraction of a millisecond
        where cvxpy's compilation costs tens)."""
        got = s.cache.get(self.name)
        if got is not None:
            return got
        n, m_eq, m_ub = s.num_vars, s.A_eq.shape[0], s.A_ub.shape[0]
        eye = sp.identity(n, format="csc")
        a = sp.vstack([s.A_eq, s.A_ub, eye, -eye], format="csc")
        lb, ub = s.lb.astype(np.float64), s.ub.astype(np.float64)
        cones = [clarabel.ZeroConeT(m_eq)] if m_eq else []
        cones.append(clarabel.NonnegativeConeT(m_ub + 2 * n))
        got = {"A": a, "tail": np.r_[s.b_ub, ub, -lb], "cones": cones, "solver": None, "b": None}
        s.cache[self.name] = got
        return got

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        comp = self._compiled(s)
        q = np.asarray(c, dtype=np.float64)
        b = np.r_[b_eq, comp["tail"]]
        if comp["solver"] is None:
            n = len(q)
            comp["solver"] = clarabel.DefaultSolver(
                sp.csc_matrix((n, n)), q, comp["A"], b, comp["cones"], self.settings
            )
        elif comp["b"] is not None and np.array_equal(comp["b"], b):
            comp["solver"].update(q=q)
        else:
            comp["solver"].update(q=q, b=b)
        comp["b"] = b
        sol = comp["solver"].solve()
        status = str(sol.status)
        if "Infeasible" in status:
            return None
        if "Solved" not in status:  # almost solved, iteration limit: let the exact solver decide
            return _milp(s, c, b_eq)
        return np.array(sol.x[: s.num_vars])  # a copy: the solver object is shared by problems of one structure


class CvxpySolver(Solver):
    """cvxpy's own DPP re-solve (parameters refilled, problem not rebuilt)."""

    name = "cvxpy"

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        got = s.cache.get(self.name)
        if got is None:
            got = _cvxpy_problem(s)
            s.cache[self.name] = got
        prob, x, cp_c, cp_b = got
        cp_c.value = c
        if cp_b is not None:
            cp_b.value = b_eq
        return _clarabel_solution(prob, x)


def _clarabel_solution(prob: cp.Problem, x: cp.Variable) -> np.ndarray | None:
    """``x`` at the optimum of ``prob`` solved by Clarabel through cvxpy, None when it is infeasible."""
    prob.solve(solver=cp.CLARABEL)
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return None
    return np.asarray(x.value)


class NaiveCvxpySolver(Solver):
    """A new cvxpy problem for every solve: the baseline the compiled paths are measured against."""

    name = "naive"

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        x = cp.Variable(s.num_vars)
        cons = [x >= s.lb, x <= s.ub]
        if s.A_ub.shape[0]:
            cons.append(s.A_ub @ x <= s.b_ub)
        if s.A_eq.shape[0]:
            cons.append(s.A_eq @ x == b_eq)
        return _clarabel_solution(cp.Problem(cp.Minimize(c @ x), cons), x)


class HighsSolver(Solver):
    """The LP through highspy on the structure's matrices, the model kept and its costs and bounds changed."""

    name = "highs"

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        return _highs_run(_cached_highs(s, self.name), s, c, b_eq)


_VERTEX = HighsSolver()

SOLVERS: dict[str, type[Solver]] = {
    "lp": ClarabelSolver,
    "cvxpy": CvxpySolver,
    "highs": HighsSolver,
    "milp": MilpSolver,
    "naive": NaiveCvxpySolver,
}


def make_solver(name: str) -> Solver:
    if name not in SOLVERS:
        raise ValueError(f"unknown solver {name!r}; known: {sorted(SOLVERS)}")
    return SOLVERS[name]()
