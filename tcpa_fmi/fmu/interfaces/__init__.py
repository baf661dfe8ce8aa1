"""The variable tables of the FMUs of ``fmus/``, one module per FMU, as plain data.

Each module defines ``INTERFACE``, an :class:`~tcpa_fmi.fmu.variables.FmuInterface`.
Nothing here imports pythonfmu: the native build, the model descriptions and
the tests read the tables without the pythonfmu flavor.
"""

from __future__ import annotations

import importlib

from tcpa_fmi.fmu.variables import FmuInterface

MODULES = {
    "AntagonisticMechanics": "antagonistic_mechanics",
    "AntagonisticP": "antagonistic_p",
    "ArmActuator": "arm_actuator",
    "ArmDynamics": "arm_dynamics",
    "ArmPiAw": "arm_pi_aw",
    "DobPiController": "dob_pi_controller",
    "ImcController": "imc_controller",
    "PiController": "pi_controller",
    "Pid2Dof": "pid2dof",
    "Reference": "reference",
    "TcpaForce": "tcpa_force",
    "TcpaLabPlant": "tcpa_lab_plant",
    "TcpaPlant": "tcpa_plant",
}
"""FMU name -> module of this package holding its table."""


class UnknownFmuError(KeyError):
    """No variable table for this FMU name."""


def load(name: str) -> FmuInterface:
    """The interface of the FMU called ``name`` (e.g. ``"PiController"``).

    Raises
    ------
    UnknownFmuError
        If no module of this package describes ``name``.
    """
    if name not in MODULES:
        raise UnknownFmuError(f"no variable table for FMU {name!r}; known: {', '.join(MODULES)}")
    return importlib.import_module(f"{__name__}.{MODULES[name]}").INTERFACE


def all_interfaces() -> tuple[FmuInterface, ...]:
    """Every FMU's interface, sorted by name."""
    return tuple(load(name) for name in sorted(MODULES))


__all__ = ["FmuInterface", "MODULES", "UnknownFmuError", "all_interfaces", "load"]
