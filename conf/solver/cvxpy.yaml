# the same LP through cvxpy DPP re-solves
name: cvxpy
