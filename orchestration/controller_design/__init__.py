"""Controller design for a measured actuator: ``orchestration.controller_design.design(...)`` and ``tcpa-fmi design``.

- :mod:`~orchestration.controller_design.plant`: the plant a design is made for (a preset or an identified ``.toml``);
- :mod:`~orchestration.controller_design.methods`: per controller kind, the method's design (mathematics in
  :mod:`tcpa_fmi.design`);
- :mod:`~orchestration.controller_design.margins`: margins of the sampled loop (python-control);
- :mod:`~orchestration.controller_design.simulation` and :mod:`~orchestration.controller_design.verification`: the closed loop
  co-simulated with the FMUs, the figures of merit and the targets' pass/fail;
- :mod:`~orchestration.controller_design.tuning`: ``--tune`` (ITAE under constraints, SciPy) and ``--robust`` (Dask);
- :mod:`~orchestration.controller_design.outputs`, :mod:`~orchestration.controller_design.figures`: preset, ``design.json``,
  ``design.md`` and figures, written atomically;
- :mod:`~orchestration.controller_design.mismatch`: the warning when a run's plant is not the one a controller was
  designed for.
"""

from orchestration.controller_design.api import DesignResult, InfeasibleTargetError, design, write_design
from orchestration.controller_design.methods import KINDS, Targets

__all__ = ["DesignResult", "InfeasibleTargetError", "KINDS", "Targets", "design", "write_design"]
