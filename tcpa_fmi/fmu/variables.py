"""Declarative FMU variable tables.

An FMU slave lists its interface as a tuple of :class:`Variable`; the slave
base class registers them with pythonfmu and the build step uses the same
table to add units and output dependencies to the model description.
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


def real_input(name: str, unit: str, description: str, start: float = 0.0) -> Variable:
    """A Real input."""
    return Variable(name, "input", "Real", unit, description, start)


def real_output(name: str, unit: str, description: str, depends_on: tuple[str, ...]) -> Variable:
    """A Real output with its direct input dependencies."""
    return Variable(name, "output", "Real", unit, description, 0.0, depends_on=depends_on)


def parameter(name: str, type_: TypeName, unit: str, description: str, tunable: bool = True) -> Variable:
    """A parameter whose start value comes from the FMU's preset."""
    return Variable(name, "parameter", type_, unit, description, start=_DEFAULTS[type_], tunable=tunable)


_DEFAULTS: dict[str, Value] = {"Real": 0.0, "Integer": 0, "Boolean": False, "String": ""}


def state(name: str, unit: str, description: str) -> Variable:
    """A continuous state of the native flavor's model exchange (declared in a slave's ``continuous_states``)."""
    return Variable(name, "local", "Real", unit, description)


SAMPLE_PERIOD_DESCRIPTION = ("sample period of the block in model exchange (time events every Ts); "
                             "in co-simulation it samples at every communication step")


def sample_period(start: float = 0.001) -> Variable:
    """The fixed parameter ``Ts`` [s] of a discrete block (or a sampled sensor) in model exchange.

    Appended at the end of a table so the value references before it stay put.
    """
    return Variable("Ts", "parameter", "Real", "s", SAMPLE_PERIOD_DESCRIPTION, start=start, tunable=False)


def sample_period_problems(value: float) -> list[str]:
    """Problems of a sample period ``Ts`` [s] (the text the native flavor logs too)."""
    if not (math.isfinite(value) and value > 0.0):
        return [f"Ts = {float(value)!r} must be finite and > 0"]
    return []
