"""``tcpa-fmi deploy``: one model as a freestanding C99 package for a microcontroller, and its runs on an emulated board.

:func:`deploy` writes the package (:mod:`.package`): the FMU's own ``model.c`` and the runtime's core, byte for byte
as in the FMU's ``sources/``, a generated ``model_interface.h`` (``TCPA_FREESTANDING``), the interface
``tcpa_<Name>.h`` / ``tcpa_<Name>.c`` with the parameters baked in, the C library subset a bare-metal target lacks
(``freestanding/``) and a ``README.md``.  For a Cortex-M target it is cross-compiled with the project's zig and
inspected (:mod:`.target`); :mod:`.qemu` runs images on QEMU's MPS2 boards through semihosting.
"""

from __future__ import annotations

from tcpa_fmi.orchestration.deploy.package import (DEPLOYABLE, DeployError, deploy)
from tcpa_fmi.orchestration.deploy.target import TARGETS

__all__ = ["DEPLOYABLE", "DeployError", "TARGETS", "deploy"]
