"""Convex-MPC baseline controller (Di Carlo et al. 2018)."""
