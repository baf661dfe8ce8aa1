"""A co-simulation instance's start values as the setter calls of one run, their ctypes arrays built once.

:class:`StartCalls` makes the calls :func:`tcpa_fmi.orchestration.master._set` makes through FMPy's methods
(each run of consecutive values of one type one call of its setter), on the FMI functions FMPy loaded, with
value-reference and value arrays kept between runs: a sweep's run refills only its sampled values.
"""

from __future__ import annotations

import itertools
from typing import Any, Callable

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2String, fmi2ValueReference
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float32, fmi3Float64, fmi3Int32, fmi3String, fmi3ValueReference

from tcpa_fmi.orchestration.plan import Setting

_WARNING = 1
"""fmi2Warning (fmi3Warning): FMPy raises on a status above it."""

_ARRAYS = {
    2: {"R": (fmi2Real, "fmi2SetReal"), "I": (fmi2Integer, "fmi2SetInteger"), "B": (fmi2Boolean, "fmi2SetBoolean"),
        "S": (fmi2String, "fmi2SetString")},
    3: {"R": (fmi3Float64, "fmi3SetFloat64"), "F": (fmi3Float32, "fmi3SetFloat32"), "I": (fmi3Int32, "fmi3SetInt32"),
        "B": (fmi3Boolean, "fmi3SetBoolean"), "S": (fmi3String, "fmi3SetString")},
}
"""FMI version -> type code -> (ctypes type of a value, FMPy's FMI function setting values of the type)."""


class StartCalls:
    """One co-simulation instance's start values as the calls :func:`tcpa_fmi.orchestration.master._set` makes, their arrays built once.

    Each run of consecutive values of one type is one call of its setter (``fmi2SetReal``, ``fmi3SetFloat64``,
    ...) with a value-reference array and a value array.  :meth:`call` makes a call on the FMI function FMPy
    loaded (the one FMPy's ``setReal`` calls) and raises FMPy's ``FMICallException`` on a status above warning
    as FMPy does; where the instance has FMPy's ``fmiCallLogger`` set, the call goes through FMPy's method
    (which logs it).  :meth:`update` refills the values a new tuple of the same variables changes, so a
    sweep's run refills only its sampled values.

    Parameters
    ----------
    fmu : FMU2Slave or FMU3Slave
    settings : tuple of Setting
    """

    def __init__(self, fmu: Any, settings: tuple[Setting, ...]):
        self.fmu = fmu
        self.settings = settings
        self.variables = [(setting.type, setting.vr) for setting in settings]
        version = 3 if isinstance(fmu, FMU3Slave) else 2
        vr_type = fmi3ValueReference if version == 3 else fmi2ValueReference
        self.calls: list[tuple[str, Any, int, Any]] = []
        """The setter calls, in order: (FMI function name, value-reference array, count, value array)."""
        self._slots: list[tuple[Any, int, bool]] = []
        """Per setting: (its value array, index in it, whether the value is a string to encode)."""
        for type_, group in itertools.groupby(settings, key=lambda setting: setting.type):
            group = list(group)
            value_type, function = _ARRAYS[version][type_]
            values = (value_type * len(group))(*(_value(type_, setting.value) for setting in group))
            vrs = (vr_type * len(group))(*(setting.vr for setting in group))
            self.calls.append((function, vrs, len(group), values))
            self._slots.extend((values, i, type_ == "S") for i in range(len(group)))
        self.fmi3 = version == 3
        self._functions: dict[str, Callable[..., Any]] = {}

    def call(self, function: str, *args: Any) -> Any:
        """Call the FMI function ``function`` (``"fmi2SetReal"``, ...) of the instance with ``args``.

        Raises
        ------
        fmpy.fmi1.FMICallException
            If it returns a status above warning.
        """
        fmu = self.fmu
        if fmu.fmiCallLogger is not None:
            return getattr(fmu, function)(*args)
        c_function = self._functions.get(function)
        if c_function is None:
            c_function = self._functions[function] = getattr(fmu.dll, function)  # FMPy's, its argtypes set
        status = c_function(*args)
        if status > _WARNING:
            raise FMICallException(function=function, status=status)
        return status

    def update(self, settings: tuple[Setting, ...]) -> bool:
        """Take the values of ``settings``; False (nothing changed) if its variables are not these, in this
        order."""
        if settings is self.settings:
            return True
        if len(settings) != len(self.settings):
            return False
        changed = []
        for i, (old, new) in enumerate(zip(self.settings, settings)):
            if new is not old:
                if (new.type, new.vr) != self.variables[i]:
                    return False
                changed.append(i)
        for i in changed:
            values, j, text = self._slots[i]
            value = settings[i].value
            values[j] = value.encode("utf-8") if text and value is not None else value
        self.settings = settings
        return True

    def set(self) -> None:
        """Set the values on the instance, in their order.

        Raises
        ------
        fmpy.fmi1.FMICallException
            If the FMU returns a status above warning.
        """
        component = self.fmu.component
        if self.fmi3:
            for function, vrs, n, values in self.calls:
                self.call(function, component, vrs, n, values, n)
        else:
            for function, vrs, n, values in self.calls:
                self.call(function, component, vrs, n, values)


def _value(type_: str, value: Any) -> Any:
    """A setting's value as its ctypes array takes it (a string as UTF-8 bytes, as FMPy's ``setString``)."""
    return value.encode("utf-8") if type_ == "S" and value is not None else value
