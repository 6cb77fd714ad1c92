"""Inference: the ILP over knowledge bases and evaluation-graph denotations, solved by its LP relaxation.

Used by learning and generation, never the reverse.
"""

from lsp_torch.inference.ilp import LPStructure, ProblemKind, build_structure, structure_key
from lsp_torch.inference.solve import SOLVERS, Solution, Solver, make_solver

__all__ = ["LPStructure", "ProblemKind", "build_structure", "structure_key", "SOLVERS", "Solution", "Solver",
           "make_solver"]  # fmt: skip
