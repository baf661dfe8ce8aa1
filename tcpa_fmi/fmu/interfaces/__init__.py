"""The variable tables of the FMUs of ``fmus/``: one TOML file per FMU, ``<Name>.toml``, plain data.

:func:`load` turns a table into an :class:`~tcpa_fmi.fmu.variables.FmuInterface`.
The pythonfmu slave, the native C generator (:mod:`tcpa_fmi.fmu.fmi2`), the
model descriptions and the tests all read it from here; nothing here imports
pythonfmu or a slave file.

A table holds ``name``, ``description``, ``preset = [preset, table]``, optional
``stop_time`` [s] and ``event_indicators``, the ``variables`` in
value-reference order (inline tables with the fields of
:class:`~tcpa_fmi.fmu.variables.Variable`; ``type`` defaults to Real, a
parameter's ``start`` to its type's zero, the thesis value coming from the
preset) and the native flavor's ``continuous_states``.  ``sample_period =
"block"`` appends the fixed parameter ``Ts`` of a discrete block (which samples
at Ts in co-simulation and model exchange alike, ``FmuInterface.sampled``),
``"sensor"`` that of a sensor sampled in model exchange.
"""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path
from typing import Any

from tcpa_fmi.fmu.variables import (PARAMETER_DEFAULTS, SAMPLE_PERIOD_DESCRIPTION, SENSOR_PERIOD_DESCRIPTION,
                                    FmuInterface, Variable, sample_period)
from tcpa_fmi.errors import TcpaFmiError

TABLES = Path(__file__).resolve().parent
"""Folder of the ``<Name>.toml`` tables."""

_SAMPLE_PERIODS = {"block": SAMPLE_PERIOD_DESCRIPTION, "sensor": SENSOR_PERIOD_DESCRIPTION}
_FIELDS = {"name", "causality", "type", "unit", "description", "start", "tunable", "depends_on"}


class InterfaceError(TcpaFmiError, KeyError):
    """No variable table for an FMU name, or a table that does not describe an interface."""


def names() -> list[str]:
    """Names of the FMUs that have a table, sorted."""
    return sorted(path.stem for path in TABLES.glob("*.toml"))


def _variable(entry: dict[str, Any], where: str, causality: str | None = None) -> Variable:
    unknown = set(entry) - _FIELDS
    if unknown or "name" not in entry:
        raise InterfaceError(f"{where}: a variable needs a name and takes only {sorted(_FIELDS)}, got {sorted(entry)}")
    fields = {"causality": causality, **entry}
    type_ = fields.setdefault("type", "Real")
    if fields["causality"] == "parameter":
        fields.setdefault("start", PARAMETER_DEFAULTS[type_])
    if "depends_on" in fields:
        fields["depends_on"] = tuple(fields["depends_on"])
    return Variable(**fields)


@functools.cache
def load(name: str) -> FmuInterface:
    """The interface of the FMU called ``name`` (e.g. ``"PiController"``), from ``<name>.toml``.

    Each table is read once per process and kept: inside a pythonfmu FMU this
    package is a copy in the FMU's extracted resources, which an importer may
    delete (after freeing the instance) while the copy stays imported, and a
    later instance of the same FMU defines its slave class again.

    Raises
    ------
    InterfaceError
        If there is no table for ``name`` or it is malformed.
    """
    path = TABLES / f"{name}.toml"
    if not path.is_file():
        raise InterfaceError(f"no variable table for FMU {name!r} ({path.name}); known: {', '.join(names())}")
    table = tomllib.loads(path.read_text(encoding="utf-8"))
    variables = tuple(_variable(entry, f"{path.name}: variables") for entry in table.get("variables", ()))
    period = table.get("sample_period")
    if period is not None:
        if period not in _SAMPLE_PERIODS:
            raise InterfaceError(f"{path.name}: sample_period = {period!r} must be one of {', '.join(_SAMPLE_PERIODS)}")
        variables += (sample_period(description=_SAMPLE_PERIODS[period]),)
    if table.get("name") != name:
        raise InterfaceError(f"{path.name}: name = {table.get('name')!r} must be the file's name {name!r}")
    return FmuInterface(
        name=name,
        description=table.get("description", ""),
        variables=variables,
        preset=tuple(table["preset"]),
        continuous_states=tuple(_variable(entry, f"{path.name}: continuous_states", "local")
                                for entry in table.get("continuous_states", ())),
        event_indicators=int(table.get("event_indicators", 0)),
        stop_time=float(table.get("stop_time", 20.0)),
        sampled=period == "block",
    )


def all_interfaces() -> tuple[FmuInterface, ...]:
    """Every FMU's interface, sorted by name."""
    return tuple(load(name) for name in names())


__all__ = ["FmuInterface", "InterfaceError", "TABLES", "all_interfaces", "load", "names"]
