"""Where a scenario's FMU files are and what their interfaces are: the files opened once per scenario."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fmpy import read_model_description

from tcpa_fmi.orchestration.errors import MissingFmuError
from tcpa_fmi.orchestration.fmu_interface import FmuInterface, open_interface
from tcpa_fmi.orchestration.scenario import Scenario, is_fmu_file


def fmu_file(component: Any, fmu_dir: Path) -> Path:
    """The FMU file of a component: its ``fmu`` path, or ``<fmu_dir>/<fmu>.fmu`` for one of this project's."""
    return component.file if component.file is not None else Path(fmu_dir) / f"{component.fmu}.fmu"


def interfaces_of(fmu_dir: Path, names: set[str]) -> dict[str, dict[str, tuple[str, str]]]:
    """{FMU name -> {variable -> (causality, type)}} for the built FMUs among ``names`` (an FMU file's path is
    its own name)."""
    out = {}
    for name in names:
        path = Path(name) if is_fmu_file(name) else fmu_dir / f"{name}.fmu"
        if path.is_file():
            md = read_model_description(str(path))
            out[name] = {v.name: (v.causality, v.type) for v in md.modelVariables}
    return out


def component_interfaces(scenario: Scenario, fmu_dir: Path) -> dict[str, FmuInterface]:
    """Component name -> the :class:`~tcpa_fmi.orchestration.fmu_interface.FmuInterface` of its FMU.

    The one place a scenario's FMUs are opened (each file once): the master's checks and instances, and the
    start-value resolver (:meth:`FmuInterface.parameters`: name -> variable with causality, variability, type,
    unit and value reference) read it.

    Raises
    ------
    MissingFmuError
        If one of this project's FMUs is not in ``fmu_dir``.
    FmuInterfaceError
        If an FMU file cannot be used (naming the scenario file, the field and the FMU).
    """
    missing = [f"components.{name}.fmu = {c.fmu!r}" for name, c in scenario.components.items()
               if c.file is None and not fmu_file(c, fmu_dir).is_file()]
    if missing:
        built = sorted(p.stem for p in Path(fmu_dir).glob("*.fmu"))
        raise MissingFmuError(
            f"{scenario.path}: {'; '.join(missing)}: no such FMU in {fmu_dir} "
            f"(built: {', '.join(built) or 'none'}; run `tcpa-fmi build`)")
    opened: dict[tuple[Path, str | None], FmuInterface] = {}
    out = {}
    for name, component in scenario.components.items():
        path = fmu_file(component, fmu_dir)
        key = (path, component.interface)
        if key not in opened:
            where = f"{scenario.path}: components.{name}.fmu = {component.written or component.fmu!r}"
            label = path.name if component.file is not None else component.fmu
            opened[key] = open_interface(path, label, component.file is None, component.interface, where)
        out[name] = opened[key]
    return out
