"""Declarative FMU variable tables.

Each FMU's interface is one :class:`FmuInterface` (a tuple of
:class:`Variable` and a few declarations), kept as plain data in
:mod:`tcpa_fmi.fmu.interfaces`: the pythonfmu slave registers the variables
with pythonfmu, the native build generates the C variable table and both
model descriptions from it, and the tests read it, without importing
pythonfmu or a slave file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Union

Value = Union[float, int, bool, str]
Causality = Literal["input", "output", "parameter", "local"]
TypeName = Literal["Real", "Integer", "Boolean", "String"]


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Attributes
    ----------
    name : str
        Variable name (the symbol of SPEC 0, e.g. ``v``, ``Kp``).
    causality : {"input", "output", "parameter", "local"}
    type : {"Real", "Integer", "Boolean", "String"}
    unit : str
        Unit symbol (``"V"``, ``"V2"``, ``"%"``, ``"s"``, ``"1/s"`` ...); ``""`` for none.
    description : str
        What the variable is; the unit is appended automatically.
    start : value
        Start value; for parameters the thesis preset (overridden by the FMU's
        ``parameters.toml``).
    tunable : bool
        Parameters only: may be changed between steps.
    depends_on : tuple of str or None
        Outputs only: the inputs the output depends on directly (feedthrough).
        ``()`` means the output depends on the state only.
    """

    name: str
    causality: Causality
    type: TypeName = "Real"
    unit: str = ""
    description: str = ""
    start: Value = 0.0
    tunable: bool = True
    depends_on: tuple[str, ...] | None = None

    @property
    def full_description(self) -> str:
        """Description with the unit in brackets."""
        return f"{self.description} [{self.unit}]" if self.unit else self.description


PARAMETERS_FILE = "parameters.toml"
"""Resource file of an FMU holding the parameter start values it was built with (both flavors)."""


@dataclass(frozen=True)
class FmuInterface:
    """The interface of one FMU: what its model description and C variable table are made of.

    Attributes
    ----------
    name : str
        FMU name (model identifier), the folder ``fmus/<name>``.
    description : str
        One-line description of the model.
    variables : tuple of Variable
        The variables in value-reference order.
    preset : (str, str)
        (preset name, table) the parameter start values come from.
    continuous_states : tuple of Variable
        Model-exchange states of the native flavor (after the variables in value-reference order).
    event_indicators : int
        Number of model-exchange event indicators of the native flavor.
    stop_time : float
        DefaultExperiment stop time [s].
    sampled : bool
        A discrete block sampling at its parameter ``Ts`` [s]: in co-simulation a
        communication step h = k Ts runs k samples with the inputs held, any
        other h is refused.  False: the model integrates exactly over h.
    """

    name: str
    description: str
    variables: tuple[Variable, ...]
    preset: tuple[str, str] = ("ch3_2", "plant")
    continuous_states: tuple[Variable, ...] = ()
    event_indicators: int = 0
    stop_time: float = 20.0
    sampled: bool = False

    @property
    def __name__(self) -> str:  # noqa: PLW3201 - read like a slave class's name by code written for slave classes
        """The FMU name, as code written for a slave class reads it (``slave.__name__``)."""
        return self.name

    def variable(self, name: str) -> Variable:
        """The variable called ``name``.

        Raises
        ------
        KeyError
            If the FMU has no such variable.
        """
        for var in self.variables:
            if var.name == name:
                return var
        raise KeyError(f"{self.name} has no variable {name!r}")

    def names(self, causality: str, type_: str | None = None) -> list[str]:
        """Names of the variables of one causality (and type, if given), in value-reference order."""
        return [v.name for v in self.variables if v.causality == causality and type_ in (None, v.type)]


PARAMETER_DEFAULTS: dict[str, Value] = {"Real": 0.0, "Integer": 0, "Boolean": False, "String": ""}
"""Start value of a parameter of each type when the table gives none (the thesis value comes from the preset)."""


SAMPLE_PERIOD_DESCRIPTION = ("sample period of the discrete block: in co-simulation a communication step "
                             "h = k Ts runs k samples (another h is refused), in model exchange time events every Ts")
SENSOR_PERIOD_DESCRIPTION = ("sample period of the sensor noise in model exchange (time events every Ts); "
                             "in co-simulation one noise sample per communication step")


def sample_period(start: float = 0.001, description: str = SAMPLE_PERIOD_DESCRIPTION) -> Variable:
    """The fixed parameter ``Ts`` [s] of a discrete block (or of a sampled sensor: :data:`SENSOR_PERIOD_DESCRIPTION`).

    Appended at the end of a table so the value references before it stay put.
    """
    return Variable("Ts", "parameter", "Real", "s", description, start=start, tunable=False)


SAMPLE_TOLERANCE = 1e-9
"""h/Ts within this of an integer k >= 1 counts as k whole sample periods."""


def samples_per_step(step_size: float, Ts: float) -> int | None:
    """Number k of sample periods ``Ts`` [s] in a communication step ``step_size`` [s], None if not whole."""
    ratio = step_size / Ts
    k = round(ratio) if math.isfinite(ratio) else 0
    return k if k >= 1 and abs(ratio - k) <= SAMPLE_TOLERANCE else None


def step_size_problem(step_size: float, Ts: float) -> str:
    """Why a communication step that is not a whole number of sample periods is refused.

    Logged as ``"<instance name>: <this>"`` by both flavors.
    """
    return (f"communication step h = {float(step_size)!r} is not a multiple of the sample period "
            f"Ts = {float(Ts)!r}")


def sample_period_problems(value: float) -> list[str]:
    """Problems of a sample period ``Ts`` [s] (the text the native flavor logs too)."""
    if not (math.isfinite(value) and value > 0.0):
        return [f"Ts = {float(value)!r} must be finite and > 0"]
    return []
