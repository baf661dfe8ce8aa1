"""The one resolver of start values and events: preset < scenario < case < ``--set``.

Every command that co-simulates, exports or plans a case (``run``, ``sweep``, ``export-fmu``,
``export-ssp``, ``design``, :func:`tcpa_fmi.orchestration.plan.make_plan`) takes its start values and
its events from here:

1. :func:`with_options` puts the command's options into the scenario: ``--preset COMPONENT=PRESET``
   replaces a component's preset, ``--set COMPONENT.VARIABLE=VALUE`` becomes the scenario's
   :attr:`~tcpa_fmi.orchestration.scenario.Scenario.overrides`.  The scenario as run carries them
   to wherever it is run (a sweep's dask workers, the loop FMU's plan).
2. :meth:`StartValues.resolve` gives one case's values per component, each with where it came from,
   in the order they are set on the FMU:

   - the component's preset: the table the FMU reads its own defaults from
     (:attr:`ComponentInterface.preset_table`), only the FMU's parameters;
   - the scenario's ``[components.NAME] parameters``;
   - the case's settings (its axes' values; a sweep sample's drawn values; a design's trial values);
   - the scenario's overrides (``--set``).

   and the scenario's events with every relative value (``{ scale = f }``) resolved against the case's
   own start value of its variable: f times the value above, or, for a variable the case sets no value
   for, f times the FMU's declared start.

A component is seen through its :class:`ComponentInterface`: its parameters (name -> causality, type,
declared start) and the preset table, if any, that its FMU reads.  :func:`interface_from_description`
makes one from an FMU's model description (FMPy's ``read_model_description``) and the table name; the
Master makes them from the FMUs it instantiates.

A component from a foreign FMU (``fmu = "path/X.fmu"``, FMI 2.0 or 3.0): make its interface with
``interface_from_description(read_model_description(path), preset_table=None)``.  With no preset table
the component takes no values from a preset (``preset =`` and ``--preset`` are then errors the caller
reports); its ``parameters``, the case and ``--set`` apply as for any component, and a relative event on
it resolves against those or against the model description's ``start``.  Nothing here reads this
project's variable tables (:mod:`tcpa_fmi.fmu.interfaces`) but :func:`interfaces_from_tables`, for checks before
a build.  With :class:`tcpa_fmi.orchestration.fmu_interface.FmuInterface` (an opened FMU file), the interface
is ``interface_from_description(fmu.description, preset_table if fmu.own else None)``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from tcpa_fmi.errors import PresetError
from tcpa_fmi.orchestration.errors import OverrideError, ScenarioError
from tcpa_fmi.orchestration.scenario import Case, Event, Scenario

PRESET_FILE = ("resources", "parameters.toml")
"""Where, inside an FMU built by tcpa-fmi, the preset its parameters default to is kept (one table)."""


@dataclass(frozen=True)
class ComponentInterface:
    """What the resolver reads of a component's FMU.

    Attributes
    ----------
    fmu : str
        The FMU's name, for messages.
    variables : dict of str to (str, str)
        Variable -> (causality, FMI type name), e.g. ``("parameter", "Real")``.
    starts : dict of str to object
        Variable -> the ``start`` its model description declares (absent if none).
    preset_table : str or None
        The table of a preset file this FMU's parameters come from (``"plant"`` for TcpaPlant); None: no
        preset applies to it.
    """

    fmu: str
    variables: Mapping[str, tuple[str, str]]
    starts: Mapping[str, Any] = field(default_factory=dict)
    preset_table: str | None = None

    @property
    def parameters(self) -> list[str]:
        """The variables of causality ``parameter``, in model-description order."""
        return [name for name, (causality, _) in self.variables.items() if causality == "parameter"]


def interface_from_description(description: Any, preset_table: str | None = None) -> ComponentInterface:
    """The :class:`ComponentInterface` of an FMU from its model description (FMPy's ``ModelDescription``,
    FMI 2.0 or 3.0) and the preset table it reads (None: none)."""
    variables = {v.name: (v.causality, v.type) for v in description.modelVariables}
    starts = {v.name: _typed(v.type, v.start) for v in description.modelVariables if v.start is not None}
    return ComponentInterface(description.modelName, variables, starts, preset_table)


def interfaces_from_tables(scenario: Scenario) -> dict[str, ComponentInterface]:
    """Component -> interface of this project's FMU it names, from the FMUs' variable tables
    (:mod:`tcpa_fmi.fmu.interfaces`) without a build: the variables, the preset table, and as declared starts
    the values of the FMU's default preset (those its model description carries).  For checks before any FMU
    is built; a co-simulation reads the FMUs' own model descriptions (the Master).

    Raises
    ------
    InterfaceError
        If a component names an FMU this project has no table for.
    """
    from tcpa_fmi.fmu.interfaces import load
    from tcpa_fmi.presets import load_preset

    out = {}
    for name, component in scenario.components.items():
        table = load(component.fmu)
        preset, preset_table = table.preset
        variables = {v.name: (v.causality, v.type) for v in table.variables}
        starts = {v.name: v.start for v in table.variables if v.start is not None}
        starts.update({k: v for k, v in load_preset(preset, preset_table).items() if k in variables})
        out[name] = ComponentInterface(component.fmu, variables, starts, preset_table)
    return out


def _typed(fmi_type: str, start: Any) -> Any:
    """A model description's ``start`` (FMPy keeps it as the text of the XML) as a Python value."""
    if not isinstance(start, str):
        return start
    try:
        if fmi_type in ("Real", "Float64", "Float32"):
            return float(start)
        if fmi_type in ("Integer", "Enumeration") or fmi_type.startswith(("Int", "UInt")):
            return int(start)
        if fmi_type == "Boolean":
            return start.strip().lower() in ("true", "1")
    except ValueError:
        return start
    return start


@dataclass(frozen=True)
class Resolved:
    """One case's start values and events.

    Attributes
    ----------
    values : dict
        Component -> {variable -> value}, in the order they are set (preset, scenario, case, ``--set``).
    sources : dict
        Component -> {variable -> where its value came from}, e.g. ``"preset ch3_2 [plant]"``,
        ``"components.plant.parameters"``, ``"case controller-PI_amplitude-1"``, ``"--set"``.
    events : tuple of Event
        The scenario's events, every value absolute (a relative one resolved against :attr:`values`).
    """

    values: dict[str, dict[str, Any]]
    sources: dict[str, dict[str, str]]
    events: tuple[Event, ...]

    def source(self, key: str) -> str:
        """Where the start value of ``component.variable`` came from ("FMU default" if nobody set it)."""
        component, _, variable = key.partition(".")
        return self.sources.get(component, {}).get(variable, "FMU default")


def with_options(scenario: Scenario, presets: Mapping[str, str] | None = None,
                 overrides: Mapping[str, Any] | None = None) -> Scenario:
    """``scenario`` with the options of a command: ``presets`` (component -> preset name or ``.toml``,
    ``--preset``) replacing the components' presets, ``overrides`` (``"component.variable" -> value``,
    ``--set``) added to its :attr:`~tcpa_fmi.orchestration.scenario.Scenario.overrides` (a later one wins).

    Raises
    ------
    ScenarioError
        If a preset names a component the scenario does not have.
    OverrideError
        If an override is not ``component.variable`` or names a component the scenario does not have.
    """
    presets, overrides = dict(presets or {}), dict(overrides or {})
    if not presets and not overrides:
        return scenario
    have = ", ".join(scenario.components)
    for component in presets:
        if component not in scenario.components:
            raise ScenarioError("--preset", "--preset", component, f"unknown component (have: {have})")
    for key, value in overrides.items():
        component, dot, variable = key.partition(".")
        if not dot or not variable or "." in variable:
            raise OverrideError(key, value, "must be COMPONENT.VARIABLE")
        if component not in scenario.components:
            raise OverrideError(key, value, f"unknown component {component!r} of scenario {scenario.id} "
                                            f"({scenario.path}; have: {have})")
    components = {name: dataclasses.replace(c, preset=presets[name]) if name in presets else c
                  for name, c in scenario.components.items()}
    return dataclasses.replace(scenario, components=components, overrides={**scenario.overrides, **overrides})


class StartValues:
    """The resolver of one scenario on its components' interfaces; each preset table is read once.

    Parameters
    ----------
    scenario : Scenario
        As run (:func:`with_options` applied).
    interfaces : dict of str to ComponentInterface
        Component name -> its FMU's interface.
    """

    def __init__(self, scenario: Scenario, interfaces: Mapping[str, ComponentInterface]):
        self.scenario = scenario
        self.interfaces = dict(interfaces)
        self._presets: dict[tuple[str, str], dict[str, Any]] = {}

    def preset_values(self, name: str) -> tuple[str | None, dict[str, Any]]:
        """(label, values) of component ``name``'s preset: its FMU's preset table, only the FMU's parameters
        (label None and no values if it has no preset or its FMU reads none).

        Raises
        ------
        ScenarioError
            If the preset or its table cannot be read (naming the scenario's ``components.NAME.preset``).
        """
        from tcpa_fmi.presets import load_preset

        preset = self.scenario.components[name].preset
        interface = self.interfaces[name]
        if preset is None or interface.preset_table is None:
            return None, {}
        key = (preset, interface.preset_table)
        if key not in self._presets:  # read once: a sweep asks for every run
            try:
                table = load_preset(preset, interface.preset_table)
            except PresetError as exc:
                raise ScenarioError(self.scenario.path, f"components.{name}.preset", preset, str(exc)) from exc
            self._presets[key] = {k: v for k, v in table.items() if interface.variables.get(k, ("",))[0] == "parameter"}
        return f"preset {preset} [{interface.preset_table}]", self._presets[key]

    def resolve(self, case: Case) -> Resolved:
        """The start values and events of ``case`` (see the module docstring).

        Raises
        ------
        ScenarioError
            If a preset cannot be read, or a relative event's variable has no numeric start value (naming
            the scenario file, ``events[i].set.component.variable`` and the value).
        """
        values: dict[str, dict[str, Any]] = {}
        sources: dict[str, dict[str, str]] = {}
        for name, component in self.scenario.components.items():
            label, preset = self.preset_values(name)
            values[name] = dict(preset)
            sources[name] = dict.fromkeys(preset, label)
            values[name].update(component.parameters)
            sources[name].update(dict.fromkeys(component.parameters, f"components.{name}.parameters"))
        for settings, source in ((case.settings, f"case {case.name}"), (self.scenario.overrides, "--set")):
            for key, value in settings.items():
                component, variable = key.split(".")
                values[component][variable] = value
                sources[component][variable] = source
        return Resolved(values, sources, tuple(self._event(i, e, values, sources) for i, e in
                                               enumerate(self.scenario.events)))

    def _event(self, index: int, event: Event, values: dict[str, dict[str, Any]],
               sources: dict[str, dict[str, str]]) -> Event:
        """``event`` with its relative values f times the case's start value (the absolute ones first)."""
        if not event.scales:
            return event
        resolved = dict(event.values)
        for key, factor in event.scales.items():
            component, variable = key.split(".")
            if variable in values[component]:
                start, source = values[component][variable], sources[component][variable]
            else:
                start, source = self.interfaces[component].starts.get(variable), f"FMU {self.interfaces[component].fmu}"
            if isinstance(start, bool) or not isinstance(start, (int, float)) or not math.isfinite(start):
                raise ScenarioError(self.scenario.path, f"events[{index}].set.{key}", {"scale": factor},
                                    f"a relative event needs a numeric start value of {key}; the start value "
                                    f"is {start!r} (from {source})")
            resolved[key] = factor * float(start)
        return Event(event.time, resolved)
