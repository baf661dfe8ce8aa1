"""Monte Carlo robustness sweeps of a scenario on dask.distributed (``tcpa-fmi sweep``).

- :mod:`~tcpa_fmi.orchestration.sweeps.sampling`: ``--vary`` distributions and reproducible per-sample draws;
- :mod:`~tcpa_fmi.orchestration.sweeps.runner`: one thread's runs of samples to their metrics;
- :mod:`~tcpa_fmi.orchestration.sweeps.execution`: batches of samples on workers that load each FMU once;
- :mod:`~tcpa_fmi.orchestration.sweeps.store`: ``sweep.json`` and the completed batches, for ``--resume``;
- :mod:`~tcpa_fmi.orchestration.sweeps.summary` and :mod:`~tcpa_fmi.orchestration.sweeps.figures`: the outputs;
- :mod:`~tcpa_fmi.orchestration.sweeps.run`: :func:`run_sweep`, tying them together.
"""

from tcpa_fmi.orchestration.sweeps.execution import run_serial
from tcpa_fmi.orchestration.sweeps.run import SweepResult, SweepSpec, on_dask, run_sweep
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError, Vary, parse_vary, parse_varies

__all__ = ["SweepOptionError", "SweepResult", "SweepSpec", "Vary", "on_dask", "parse_vary", "parse_varies",
           "run_serial", "run_sweep"]
