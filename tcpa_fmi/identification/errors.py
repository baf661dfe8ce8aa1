"""The identification's failure (its own light module, so the CLI can catch it without importing SciPy's signal tools)."""

from tcpa_fmi.errors import TcpaFmiError


class IdentificationError(TcpaFmiError, ValueError):
    """The identification failed numerically (no valid model of the requested order)."""
