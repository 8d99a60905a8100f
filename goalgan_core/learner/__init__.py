"""Policy optimisation: Gaussian MLP policy, linear baseline, GAE, CG and TRPO."""
