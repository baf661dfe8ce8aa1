"""Monte Carlo robustness sweeps of a scenario on dask.distributed (``tcpa-fmi sweep``).

- :mod:`~orchestration.sweep.sampling`: ``--vary`` distributions and reproducible per-sample draws;
- :mod:`~orchestration.sweep.execution`: batches of samples on workers that load each FMU once;
- :mod:`~orchestration.sweep.store`: ``sweep.json`` and the completed batches, for ``--resume``;
- :mod:`~orchestration.sweep.summary` and :mod:`~orchestration.sweep.figures`: the outputs;
- :mod:`~orchestration.sweep.run`: :func:`run_sweep`, tying them together.
"""

from orchestration.sweep.execution import run_serial
from orchestration.sweep.run import SweepResult, SweepSpec, on_dask, run_sweep
from orchestration.sweep.sampling import SweepOptionError, Vary, parse_vary, parse_varies

__all__ = ["SweepOptionError", "SweepResult", "SweepSpec", "Vary", "on_dask", "parse_vary", "parse_varies",
           "run_serial", "run_sweep"]
