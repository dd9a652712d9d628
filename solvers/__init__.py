"""Exact schedulers (A*, CP-SAT, ILP) and the one registry of algorithm
names with the shared :func:`solve` entry point."""

from solvers.registry import ALGORITHMS, AlgorithmSpec, available, solve

__all__ = ["ALGORITHMS", "AlgorithmSpec", "available", "solve"]
