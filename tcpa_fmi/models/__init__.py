"""Plant models: pure step functions of (state, input, parameters)."""
