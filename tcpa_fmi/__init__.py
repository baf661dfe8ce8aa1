"""tcpa-fmi: twisted and coiled polymer actuator models and controllers as FMUs, and their co-simulation.

Two layers under one import name:

- the **model layer** -- plain-Python mathematics that the FMUs bundle and every in-process run shares:
  :mod:`tcpa_fmi.models`, :mod:`tcpa_fmi.controllers`, :mod:`tcpa_fmi.synthesis` (controller design
  mathematics), :mod:`tcpa_fmi.identification`, :mod:`tcpa_fmi.metrics`, :mod:`tcpa_fmi.signals`,
  :mod:`tcpa_fmi.presets` and the FMU generator :mod:`tcpa_fmi.fmu`.  It never imports the other layer;
- the **orchestration layer** :mod:`tcpa_fmi.orchestration` -- scenarios, the co-simulation master, results,
  figures, report, sweeps, controller design for a measured actuator, and the ``tcpa-fmi`` command line.

The commands as Python functions are attributes of this package, loaded on first use so that
``import tcpa_fmi`` stays cheap (and the FMUs, which bundle the model layer only, never load them):

- :func:`run` -- co-simulate a scenario; per case a NumPy structured array as :func:`fmpy.simulate_fmu`
  returns, the metrics and the thesis claims; files only with ``out``;
- :func:`sweep` -- a Monte Carlo robustness sweep;
- :func:`design` -- design, tune and verify a controller (``tcpa-fmi design``);
- :func:`identify` -- a Hammerstein plant from a pulse-response CSV;
- :func:`fmu_path` and :func:`build` -- a built FMU (built on first use), or a build;
- :func:`validate`, :func:`references`, :func:`reproduce`, :func:`export_fmu`, :func:`export_ssp`,
  :func:`run_ssp` -- the other commands; :func:`validate_fmu_file` checks any FMU against a reference;
- :func:`deploy`, :func:`pil`, :func:`run_realtime` -- a controller on a microcontroller, processor in the
  loop on an emulated board, a run paced to the wall clock.

>>> import tcpa_fmi
>>> result = tcpa_fmi.run("ch3_2_step", cases=["controller-PI-AW_amplitude-6"])   # doctest: +SKIP
>>> result.results["controller-PI-AW_amplitude-6"]["plant.y"].max()                 # doctest: +SKIP
"""

__version__ = "0.1.0"

SUBMODULES = ("bounds", "controllers", "errors", "fmu", "identification", "locations", "metrics", "models",
              "orchestration", "presets", "signals", "synthesis")
"""What ``tcpa_fmi.<name>`` loads on first access, without an import statement."""

API = {name: "api" for name in ("RunResult", "build", "design", "export_fmu", "export_ssp", "fmu_path", "identify",
                                  "references", "reproduce", "run", "run_ssp", "sweep", "validate")}
API |= {"deploy": "deploy.package", "pil": "deploy.pil", "run_realtime": "native_loop.realtime",
        "validate_fmu_file": "fmu_check"}
"""The commands as functions (name -> its module under :mod:`tcpa_fmi.orchestration`), loaded on first access."""

__all__ = sorted(API)


def __getattr__(name: str):
    import importlib

    if name in API:
        return getattr(importlib.import_module(f"{__name__}.orchestration.{API[name]}"), name)
    if name in SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *SUBMODULES, *API])
