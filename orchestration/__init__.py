"""Co-simulation of the tcpa-fmi FMUs with FMPy: scenarios, master, results, figures, report, CLI.

The Python API (:mod:`orchestration.api`; importing this package stays cheap, each function
imports what it needs; the implementations live in subpackages named apart from these functions,
:mod:`orchestration.sweeps` and :mod:`orchestration.controller_design`, so importing them never
replaces a function):

- :func:`run` -- co-simulate a scenario; per case a NumPy structured array as
  :func:`fmpy.simulate_fmu` returns, the metrics and the thesis claims; files only with ``out``;
- :func:`sweep` -- a Monte Carlo robustness sweep;
- :func:`design` -- design, tune and verify a controller (``tcpa-fmi design``);
- :func:`identify` -- a Hammerstein plant from a pulse-response CSV;
- :func:`fmu_path` and :func:`build` -- a built FMU (built on first use), or a build.

>>> import orchestration
>>> result = orchestration.run("ch3_2_step", cases=["controller-PI-AW_amplitude-6"])   # doctest: +SKIP
>>> result.results["controller-PI-AW_amplitude-6"]["plant.y"].max()                     # doctest: +SKIP
"""

from orchestration.api import RunResult, build, design, fmu_path, identify, run, sweep

__all__ = ["RunResult", "build", "design", "fmu_path", "identify", "run", "sweep"]
