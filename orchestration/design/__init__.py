"""Controller design for a measured actuator: ``orchestration.design.design(...)`` and ``tcpa-fmi design``.

- :mod:`~orchestration.design.plant`: the plant a design is made for (a preset or an identified ``.toml``);
- :mod:`~orchestration.design.methods`: per controller kind, the method's design (mathematics in
  :mod:`tcpa_fmi.design`);
- :mod:`~orchestration.design.margins`: margins of the sampled loop (python-control);
- :mod:`~orchestration.design.simulation` and :mod:`~orchestration.design.verification`: the closed loop
  co-simulated with the FMUs, the figures of merit and the targets' pass/fail;
- :mod:`~orchestration.design.tuning`: ``--tune`` (ITAE under constraints, SciPy) and ``--robust`` (Dask);
- :mod:`~orchestration.design.outputs`, :mod:`~orchestration.design.figures`: preset, ``design.json``,
  ``design.md`` and figures, written atomically;
- :mod:`~orchestration.design.mismatch`: the warning when a run's plant is not the one a controller was
  designed for.
"""

from orchestration.design.api import DesignResult, InfeasibleTargetError, design, write_design
from orchestration.design.methods import KINDS, Targets

__all__ = ["DesignResult", "InfeasibleTargetError", "KINDS", "Targets", "design", "write_design"]
