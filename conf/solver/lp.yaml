# LP relaxation compiled once per structure by cvxpy, re-solved by Clarabel on the compiled matrices
name: lp
