"""tcpa-fmi: twisted and coiled polymer actuator models and controllers.

The subpackages hold plain-Python mathematics (``models``, ``controllers``,
``signals``, ``metrics``) that the FMU slaves in ``fmus/`` call, so the FMUs,
the tests and any in-process run share one implementation.  This module
imports nothing heavy: it is bundled inside every FMU.  The subpackages are
attributes loaded on first use (``tcpa_fmi.models.lti``, ``tcpa_fmi.metrics.overshoot_pct``,
``tcpa_fmi.presets.load_preset``, ``tcpa_fmi.design``, ``tcpa_fmi.identification``);
co-simulation of the FMUs is :mod:`orchestration` (``orchestration.run``).
"""

__version__ = "0.1.0"

SUBMODULES = ("bounds", "controllers", "design", "errors", "identification", "locations", "metrics", "models",
              "presets", "signals")
"""What ``tcpa_fmi.<name>`` loads on first access, without an import statement."""


def __getattr__(name: str):
    if name in SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *SUBMODULES])
