"""The interface of an FMU a scenario uses: its variables as its ``modelDescription.xml`` declares them.

A component of a scenario names one of this project's FMUs (``fmu = "TcpaPlant"``, from the build folder)
or any FMU file (``fmu = "plant/X.fmu"``: a value ending in ``.fmu``, relative to the scenario file's folder,
or absolute).  Either way, :func:`open_interface` reads the FMU (FMI 2.0 or 3.0) after unpacking it into a
private temporary folder (:func:`tcpa_fmi.orchestration.fmu_check.safe_extract`: entries with absolute paths,
``..`` or links refused), checks that it has a binary of this platform for the interface the component uses,
and returns an :class:`FmuInterface`: name -> :class:`Variable` (causality, variability, type, unit, value
reference, start value, declared dependencies).  The scenario's fields are checked against it
(:func:`tcpa_fmi.orchestration.scenario.check_interfaces`), the master instantiates the FMU from it
(:func:`instantiation_folder`), and the start-value resolver reads a component's parameters from
:meth:`FmuInterface.parameters`.

Types.  The scalars of FMI 2.0 (Real, Integer, Boolean) and FMI 3.0 (Float64, Float32, Int32, Boolean) are
supported; FMI 2.0's Real and FMI 3.0's Float64 are one type (:attr:`Variable.kind` ``"Float64"``), as are
Integer and Int32 (``"Int32"``), so FMUs of both versions connect in one scenario.  This project's FMUs also
have String parameters.  A foreign FMU's variables of other kinds (Enumeration, String, the other integer
types, arrays, clocks) are refused when a scenario touches them (:meth:`FmuInterface.unsupported`) and
ignored otherwise.

Interfaces.  ``interface = "cs"`` (co-simulation) or ``"me"`` (model exchange) on a component; by default
co-simulation where the FMU has it, else model exchange (:func:`choose_interface`).
"""

from __future__ import annotations

import difflib
import shutil
import tempfile
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tcpa_fmi.errors import TcpaFmiError

KINDS = {"Real": "Float64", "Float64": "Float64", "Float32": "Float32", "Integer": "Int32", "Int32": "Int32",
         "Boolean": "Boolean"}
"""Declared FMI 2.0 / 3.0 type -> the scalar kind a scenario can use (FMI 2.0 Real is FMI 3.0 Float64)."""
OWN_KINDS = dict(KINDS, String="String", Enumeration="Int32")
"""This project's FMUs: also their String (and Enumeration) parameters."""
INTERFACES = ("cs", "me")
"""Values of a component's ``interface``: co-simulation, model exchange."""


class FmuInterfaceError(TcpaFmiError, ValueError):
    """An FMU a scenario names cannot be used (unsafe archive, malformed description, no binary, no
    interface); the message names the scenario file, the field and the FMU."""


@dataclass(frozen=True)
class Variable:
    """One variable of an FMU, as its model description declares it."""

    name: str
    causality: str
    """``parameter``, ``calculatedParameter``, ``input``, ``output``, ``local``, ``independent``, ..."""
    variability: str
    """``constant``, ``fixed``, ``tunable``, ``discrete``, ``continuous``."""
    type: str
    """The declared type name: ``Real``, ``Integer``, ``Boolean``, ``Float64``, ``Int32``, ..."""
    kind: str | None
    """The scalar kind a scenario can use (:data:`KINDS`), None for an unsupported one."""
    unit: str | None
    value_reference: int
    start: Any
    description: str = ""


@dataclass
class FmuInterface:
    """What a scenario can use of one FMU file: its version, interfaces and variables.

    Attributes
    ----------
    path : Path
        The FMU file.
    label : str
        How messages name it: ``TcpaPlant`` for one of this project's FMUs, the file name otherwise.
    own : bool
        One of this project's FMUs (from the build folder): presets apply to it.
    fmi_version : int
        2 or 3.
    description : Any
        FMPy's ``ModelDescription``.
    variables : dict
        Name -> :class:`Variable`, in the order of the model description.
    """

    path: Path
    label: str
    own: bool
    fmi_version: int
    description: Any
    variables: dict[str, Variable] = field(default_factory=dict)

    @property
    def interfaces(self) -> tuple[str, ...]:
        """``cs`` and/or ``me``: what the FMU implements."""
        md = self.description
        return tuple(k for k, v in (("cs", md.coSimulation), ("me", md.modelExchange)) if v is not None)

    @property
    def once_per_process(self) -> bool:
        """The FMU's ``canBeInstantiatedOnlyOncePerProcess`` (of either interface)."""
        return once_per_process(self.description)

    def closest(self, name: str, causalities: tuple[str, ...] = ()) -> list[str]:
        """Up to three names of the FMU closest to ``name`` (of the given causalities, if any)."""
        names = [v.name for v in self.variables.values() if not causalities or v.causality in causalities]
        return difflib.get_close_matches(name, names, n=3, cutoff=0.5)

    def unsupported(self, name: str) -> str | None:
        """Why a scenario cannot use variable ``name`` (its kind), or None if it can."""
        variable = self.variables[name]
        if variable.kind is not None:
            return None
        supported = ", ".join(sorted(set(OWN_KINDS if self.own else KINDS)))
        return f"its type {variable.type} is not supported (supported: {supported})"

    def parameters(self) -> dict[str, Variable]:
        """The variables a start value may be set on: causality ``parameter`` (and tunable or fixed inputs)."""
        return {n: v for n, v in self.variables.items() if v.causality in ("parameter", "input")}

    def dependencies(self, output: str) -> tuple[str, ...] | None:
        """The inputs and states an output declares it depends on directly; None if it declares none (then it
        depends on every input, FMI 2.0 section 2.2.8 and FMI 3.0 section 2.4.8)."""
        for unknown in self.description.outputs:
            if unknown.variable.name == output:
                deps = unknown.dependencies
                return None if deps is None else tuple(d.name for d in deps)
        return None


def once_per_process(description: Any) -> bool:
    """Whether an FMU's FMPy ``ModelDescription`` says ``canBeInstantiatedOnlyOncePerProcess`` on either of
    its interfaces."""
    return any(bool(getattr(interface, "canBeInstantiatedOnlyOncePerProcess", False))
               for interface in (description.coSimulation, description.modelExchange) if interface is not None)


def _unit(variable: Any) -> str | None:
    unit = getattr(variable, "unit", None)
    declared = getattr(variable, "declaredType", None)
    if unit is None and declared is not None:
        unit = getattr(declared, "unit", None)
    return unit or None


def _variables(md: Any, own: bool) -> dict[str, Variable]:
    kinds = OWN_KINDS if own else KINDS
    table = {}
    for v in md.modelVariables:
        kind = kinds.get(v.type)
        if getattr(v, "dimensions", None) or v.type == "Clock" or getattr(v, "clocks", None):
            kind = None  # arrays and clocked variables: not scalars a fixed-step master moves
        table[v.name] = Variable(v.name, v.causality, v.variability or "continuous", v.type, kind, _unit(v),
                                 int(v.valueReference), v.start, v.description or "")
    return table


def choose_interface(fmu: FmuInterface, asked: str | None, where: str) -> str:
    """The interface a component uses: ``asked``, else co-simulation where the FMU has it, else model exchange.

    Raises
    ------
    FmuInterfaceError
        If the FMU lacks the interface asked for (or has neither), naming ``where``.
    """
    has = fmu.interfaces
    chosen = asked if asked is not None else ("cs" if "cs" in has else "me")
    if chosen not in has:
        names = {"cs": "co-simulation", "me": "model exchange"}
        raise FmuInterfaceError(f"{where}: {fmu.label} has no {names[chosen]} interface "
                                f"(it has: {', '.join(names[k] for k in has) or 'none'})")
    return chosen


def open_interface(path: Path, label: str, own: bool, interface: str | None, where: str) -> FmuInterface:
    """Read the FMU ``path`` (unpacked into a private temporary folder, removed again) and check its binary.

    Parameters
    ----------
    path : Path
        The FMU file.
    label : str
        How messages name it.
    own : bool
        One of this project's FMUs.
    interface : {"cs", "me"} or None
        The component's ``interface`` (None: :func:`choose_interface`'s default).
    where : str
        ``<scenario file>: components.<name>.fmu = '<value>'``, prefixed to every message.

    Raises
    ------
    FmuInterfaceError
        For an unsafe archive, a malformed description, an FMI version other than 2.0 and 3.0, a missing
        interface or a missing binary of this platform (naming the platforms the FMU has).
    """
    from tcpa_fmi.orchestration.fmu_check import FmuFileError, _check_binary, _read_description

    folder = Path(tempfile.mkdtemp(prefix="tcpa-fmi-fmu-"))
    try:
        try:
            safe_unpack(path, folder)
            md = _read_description(path, folder)
        except FmuFileError as exc:
            raise FmuInterfaceError(f"{where}: {exc}") from None
        version = str(md.fmiVersion)
        if not version.startswith(("2.", "3.")):
            raise FmuInterfaceError(f"{where}: FMI version {version} is not supported (FMI 2.0 and 3.0 are)")
        fmu = FmuInterface(Path(path), label, own, int(version[0]), md, _variables(md, own))
        chosen = choose_interface(fmu, interface, where)
        try:
            _check_binary(path, folder, md, chosen)
        except FmuFileError as exc:
            raise FmuInterfaceError(f"{where}: {exc}") from None
        return fmu
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def safe_unpack(path: Path, folder: Path) -> None:
    """Unpack the FMU ``path`` into ``folder`` (:func:`tcpa_fmi.orchestration.fmu_check.safe_extract`)."""
    from tcpa_fmi.orchestration.fmu_check import safe_extract

    safe_extract(Path(path), folder)


def instantiation_folder(fmu: FmuInterface) -> str:
    """A new private folder holding ``fmu`` unpacked, for one instance (the caller removes it)."""
    folder = Path(tempfile.mkdtemp(prefix="tcpa-fmi-instance-"))
    try:
        safe_unpack(fmu.path, folder)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return str(folder)


_ONCE_LOCK = threading.Lock()
_ONCE_HELD: dict[str, str] = {}
"""Instantiation token of an FMU that can be instantiated only once per process -> who holds it."""


def claim_single_instance(fmu: FmuInterface, holder: str) -> None:
    """Record that ``holder`` instantiates ``fmu`` (which can be instantiated only once per process).

    Raises
    ------
    FmuInterfaceError
        If another instance of it lives in this process (a second component of it, or a concurrent run in a
        thread of this process): such an FMU runs in one instance per process, so sweeps run it with process
        workers.
    """
    with _ONCE_LOCK:
        token = fmu.description.guid
        if token in _ONCE_HELD:
            raise FmuInterfaceError(
                f"{holder}: {fmu.label} can be instantiated only once per process "
                f"(canBeInstantiatedOnlyOncePerProcess) and {_ONCE_HELD[token]} holds its instance; run one "
                f"instance per process (process workers)")
        _ONCE_HELD[token] = holder


def release_single_instance(fmu: FmuInterface) -> None:
    """The instance :func:`claim_single_instance` recorded is freed."""
    with _ONCE_LOCK:
        _ONCE_HELD.pop(fmu.description.guid, None)
