"""Solving the LP relaxation of the inference ILP, with an integrality check and an exact fallback.

Back ends (``conf/solver``):

- ``lp`` (default): each LP structure is compiled once by cvxpy (DPP, scores and γ* as parameters); a solve only
  fills the parameter values into the compiled matrices (as cvxpylayers does) and re-solves with Clarabel,
  whose solver object is kept and updated in place.
- ``cvxpy``: the same problem re-solved through cvxpy's own DPP path (for comparison).
- ``highs``: the same LP with HiGHS (vertex solutions), through highspy; the speed floor in the benchmark.
- ``milp``: the exact ILP with HiGHS's branch and bound (scipy.optimize.milp).
- ``naive``: a new cvxpy problem per solve (the benchmark's baseline).

An LP answer is rounded; it counts as integral when rounding moved nothing, and the rounded point is kept when it
is feasible and as good as the LP optimum; otherwise the exact MILP answers (``fallback``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import clarabel
import cvxpy as cp
import highspy
import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, milp

from lsp_torch.inference.ilp import LPStructure, ProblemKind

__all__ = ["Solution", "Solver", "SOLVERS", "make_solver"]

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
        if s.kind is not ProblemKind.PREDICT and gold is None:
            raise ValueError(f"a {s.kind.value} problem needs the gold denotation")
        if gold is not None and gold.shape != (s.num_entities,):
            raise ValueError(f"gold has shape {gold.shape}, expected ({s.num_entities},)")
        t0 = time.perf_counter()
        c = s.objective(cat_scores, rel_scores, gold)
        b_eq = s.rhs_eq(gold)
        const = float(gold.sum()) if s.kind is ProblemKind.LOSS and gold is not None else 0.0
        x = self._lp(s, c, b_eq)
        if x is None:
            return Solution("infeasible", float("-inf"), None, False, False, time.perf_counter() - t0)
        if self.exact:
            xr = np.round(x)
            return Solution("optimal", float(-(c @ xr)) + const, xr, True, False, time.perf_counter() - t0)
        xr = np.round(x)
        integral = bool(np.abs(x - xr).max() < INTEGRALITY_TOL) and _feasible(s, xr, b_eq)
        fallback = False
        if not integral and not (_feasible(s, xr, b_eq) and c @ xr <= c @ x + 1e-6):
            exact = _milp(s, c, b_eq)
            fallback = True
            if exact is None:  # cannot happen when the LP was feasible and bounded, but never trust a tolerance
                return Solution("infeasible", float("-inf"), None, False, True, time.perf_counter() - t0)
            xr = exact
        return Solution("optimal", float(-(c @ xr)) + const, xr, integral, fallback, time.perf_counter() - t0)


def _milp(s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
    cons = []
    if s.A_ub.shape[0]:
        cons.append(LinearConstraint(s.A_ub, -np.inf, s.b_ub))
    if s.A_eq.shape[0]:
        cons.append(LinearConstraint(s.A_eq, b_eq, b_eq))
    res = milp(c, integrality=np.ones(s.num_vars), bounds=Bounds(s.lb, s.ub), constraints=cons)
    return np.round(res.x) if res.status == 0 and res.x is not None else None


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
        got = s.cache.get(self.name)
        if got is None:
            prob, _, c, b = _cvxpy_problem(s)
            data, _, _ = prob.get_problem_data(cp.CLARABEL)
            got = {"param_prob": data["param_prob"], "dims": data["dims"], "c": c, "b": b, "solver": None}
            s.cache[self.name] = got
        return got

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        comp = self._compiled(s)
        values = {comp["c"].id: c}
        if comp["b"] is not None:
            values[comp["b"].id] = b_eq
        q, _, neg_a, b = comp["param_prob"].apply_parameters(values, keep_zeros=True)
        if comp["solver"] is None:
            dims = comp["dims"]
            cones = []
            if dims.zero:
                cones.append(clarabel.ZeroConeT(dims.zero))
            if dims.nonneg:
                cones.append(clarabel.NonnegativeConeT(dims.nonneg))
            a = sp.csc_matrix(-neg_a)
            comp["solver"] = clarabel.DefaultSolver(sp.csc_matrix((len(q), len(q))), q, a, b, cones, self.settings)
        else:
            comp["solver"].update(q=q, b=b)
        sol = comp["solver"].solve()
        status = str(sol.status)
        if "Infeasible" in status:
            return None
        if "Solved" not in status:  # almost solved, iteration limit: let the exact solver decide
            return _milp(s, c, b_eq)
        return np.asarray(sol.x[: s.num_vars])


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
        prob = cp.Problem(cp.Minimize(c @ x), cons)
        prob.solve(solver=cp.CLARABEL)
        if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            return None
        return np.asarray(x.value)


class HighsSolver(Solver):
    """The LP through highspy on the structure's matrices, the model kept and its costs and bounds changed."""

    name = "highs"

    def _model(self, s: LPStructure) -> highspy.Highs:
        h = s.cache.get(self.name)
        if h is None:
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
            s.cache[self.name] = h
        return h

    def _lp(self, s: LPStructure, c: np.ndarray, b_eq: np.ndarray) -> np.ndarray | None:
        h = self._model(s)
        h.changeColsCost(s.num_vars, np.arange(s.num_vars, dtype=np.int32), c)
        if s.A_eq.shape[0]:
            rows = np.arange(s.A_ub.shape[0], s.A_ub.shape[0] + s.A_eq.shape[0], dtype=np.int32)
            h.changeRowsBounds(len(rows), rows, b_eq, b_eq)
        h.run()
        status = h.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            return None
        if status != highspy.HighsModelStatus.kOptimal:
            return _milp(s, c, b_eq)
        return np.asarray(h.getSolution().col_value)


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
