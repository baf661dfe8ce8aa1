"""Discrete controllers at the co-simulation step: pure functions of (state, input, parameters)."""
