"""``--preset`` and ``--set`` for the commands that take a scenario object (``sweep``, ``export-fmu``).

:func:`scenario_with` returns the scenario as ``tcpa-fmi run`` would co-simulate it with those options:
a component's preset replaced (``--preset COMPONENT=PRESET``), and ``--set COMPONENT.PARAM=VALUE``
applied over the presets, the scenario's parameters and every case's own settings (the master's order);
relative events (``{ scale = f }``) follow the plant the options give.  A case's own settings, such as
``anti_windup`` in ``ch3_2_step``, still apply over a preset (only ``--set`` overrides them).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from tcpa_fmi.orchestration.errors import OverrideError, ScenarioError
from tcpa_fmi.orchestration.scenario import Scenario, resolve_scaled_events


def scenario_with(scenario: Scenario, presets: dict[str, str] | None = None,
                  overrides: dict[str, Any] | None = None) -> Scenario:
    """``scenario`` with ``presets`` (component -> preset) and ``overrides`` ("component.param" -> value).

    Raises
    ------
    ScenarioError
        If a preset or an override names a component the scenario does not have.
    """
    presets, overrides = dict(presets or {}), dict(overrides or {})
    for component in presets:
        if component not in scenario.components:
            raise ScenarioError("--preset", "--preset", component,
                                f"unknown component (have: {', '.join(scenario.components)})")
    components = {}
    for name, c in scenario.components.items():
        params = dict(c.parameters)
        for key, value in overrides.items():
            target, _, variable = key.partition(".")
            if target == name:
                params[variable] = value
        components[name] = replace(c, preset=presets.get(name, c.preset), parameters=params)
    for key in overrides:
        if key.split(".")[0] not in scenario.components:
            component = key.split(".")[0]
            raise OverrideError(key, overrides[key], f"unknown component {component!r} "
                                                     f"(have: {', '.join(scenario.components)})")
    axes = {axis: {label: {k: overrides.get(k, v) for k, v in settings.items()} for label, settings in variants.items()}
            for axis, variants in scenario.axes.items()}
    changed = replace(scenario, components=components, axes=axes)
    return resolve_scaled_events(changed, None, overrides) if any(e.scales for e in scenario.events) else changed
