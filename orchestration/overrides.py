"""``--set COMPONENT.PARAM=VALUE`` (the API's ``set=``): checked against the scenario and its FMUs.

The master applies the overrides after presets, scenario and case values; :func:`check_overrides`
is run once, before any FMU is instantiated, so a wrong component, variable or value is reported
as bad input naming the option (:class:`~tcpa_fmi.orchestration.errors.OverrideError`) rather than failing
in the middle of a run.
"""

from __future__ import annotations

from typing import Any

from tcpa_fmi.orchestration.errors import OverrideError, override_text
from tcpa_fmi.orchestration.scenario import Scenario


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _takes(fmi_type: str, value: Any) -> bool:
    """Whether a variable of ``fmi_type`` (FMI 2.0 type name) can take ``value`` without a lossy conversion."""
    if fmi_type in ("Real", "Float64", "Float32"):
        return _is_number(value)
    if fmi_type in ("Integer", "Enumeration") or fmi_type.startswith(("Int", "UInt")):
        return _is_number(value) and float(value).is_integer()
    if fmi_type == "Boolean":
        return isinstance(value, bool)
    if fmi_type == "String":
        return isinstance(value, str)
    return False


def check_overrides(scenario: Scenario, interfaces: dict[str, dict[str, tuple[str, str]]],
                    overrides: dict[str, Any]) -> None:
    """Check every override names a component, a variable of its FMU and a value of the variable's type.

    Parameters
    ----------
    scenario : Scenario
    interfaces : dict
        ``{FMU name -> {variable -> (causality, type)}}`` (:func:`tcpa_fmi.orchestration.fmu_files.interfaces_of`).
    overrides : dict
        ``"component.variable" -> value``.

    Raises
    ------
    OverrideError
        For the first override that names an unknown component or variable, or whose value the
        variable's type cannot take (``'abc'`` for a Real, ``2.5`` for an Integer).
    """
    for key, value in overrides.items():
        component, _, variable = key.partition(".")
        if component not in scenario.components:
            raise OverrideError(key, value, f"unknown component {component!r} "
                                            f"(have: {', '.join(scenario.components)})")
        fmu = scenario.components[component].fmu
        if fmu not in interfaces:
            continue  # not built: the master reports the missing FMU
        if variable not in interfaces[fmu]:
            import difflib

            close = difflib.get_close_matches(variable, list(interfaces[fmu]), n=3, cutoff=0.5)
            raise OverrideError(key, value, f"FMU {fmu} has no variable {variable!r}"
                                + (f" (closest: {', '.join(close)})" if close else ""))
        fmi_type = interfaces[fmu][variable][1]
        if not _takes(fmi_type, value):
            shown = repr(value) if isinstance(value, str) else override_text(value)
            article = "an" if fmi_type[0] in "AEIOU" else "a"
            raise OverrideError(key, value, f"{shown} is not {article} {fmi_type} ({fmu}.{variable})")
