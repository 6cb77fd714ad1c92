# the exact ILP (scipy.optimize.milp, HiGHS branch and bound)
name: milp
