"""Controller design for a measured actuator: ``tcpa_fmi.orchestration.controller_design.design(...)`` and ``tcpa-fmi design``.

- :mod:`~tcpa_fmi.orchestration.controller_design.plant`: the plant a design is made for (a preset or an identified ``.toml``);
- :mod:`~tcpa_fmi.orchestration.controller_design.methods`: per controller kind, the method's design (mathematics in
  :mod:`tcpa_fmi.synthesis`);
- :mod:`~tcpa_fmi.orchestration.controller_design.margins`: margins of the sampled loop (python-control);
- :mod:`~tcpa_fmi.orchestration.controller_design.simulation` and :mod:`~tcpa_fmi.orchestration.controller_design.verification`: the closed loop
  co-simulated with the FMUs, the figures of merit and the targets' pass/fail;
- :mod:`~tcpa_fmi.orchestration.controller_design.tuning`: ``--tune`` (ITAE under constraints, SciPy) and ``--robust`` (Dask);
- :mod:`~tcpa_fmi.orchestration.controller_design.outputs`, :mod:`~tcpa_fmi.orchestration.controller_design.figures`: preset, ``design.json``,
  ``design.md`` and figures, written atomically;
- :mod:`~tcpa_fmi.orchestration.controller_design.mismatch`: the warning when a run's plant is not the one a controller was
  designed for.
"""

from tcpa_fmi.orchestration.controller_design.api import DesignResult, InfeasibleTargetError, design, write_design
from tcpa_fmi.orchestration.controller_design.methods import KINDS, Targets

__all__ = ["DesignResult", "InfeasibleTargetError", "KINDS", "Targets", "design", "write_design"]
