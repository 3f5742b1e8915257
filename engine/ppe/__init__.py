"""The pressure Poisson equation: assembly (assemble.py) and solvers (solve.py)."""
