"""No silent mismatch: a controller designed for one plant, run on another.

A controller preset with a ``[design]`` table (written by ``tcpa-fmi design``; the thesis presets
``ch3_3`` and ``ch3_4`` carry one too) records the plant coefficients its model-based parameters
were designed for (the DOB's nominal model, the IMC's model, a designed PI's gains).  When the
plant of a run (a ``TcpaPlant`` fed back to the controller's ``y``: its preset, the scenario's
parameters and ``--set``) differs by value, :func:`mismatch_warnings` returns one message per
controller naming it, the parameters it keeps and the ``tcpa-fmi design`` command that fixes it.
The antagonistic plants of ``Pid2Dof`` are not compared (their force and mechanics tables are not
the pair's voltage model).
"""

from __future__ import annotations

import math
from typing import Any

from orchestration.scenario import Scenario
from tcpa_fmi.errors import PresetError
from tcpa_fmi.presets import _read, load_preset

KEPT = {"PiController": ("pi", ("Kp", "Ki")), "DobPiController": ("dob", ("a", "b", "Tc", "Kp", "Ki")),
        "ImcController": ("imc", ("a0", "a1", "a2", "b0", "lambda"))}
"""Controller FMU -> (preset table, the parameters a design sets)."""
KIND = {"PiController": "pi-aw", "DobPiController": "dob", "ImcController": "imc"}


def _plant_of(scenario: Scenario, controller: str) -> str | None:
    for source, target in scenario.connections:
        if target == f"{controller}.y":
            name = source.split(".")[0]
            return name if scenario.components[name].fmu == "TcpaPlant" else None
    return None


def _plant_values(scenario: Scenario, plant: str, preset: str | None, overrides: dict[str, Any]) -> dict[str, float]:
    values: dict[str, Any] = {}
    if preset is not None:
        values.update(load_preset(preset, "plant"))
    values.update(scenario.components[plant].parameters)
    values.update({k.split(".")[1]: v for k, v in overrides.items() if k.split(".")[0] == plant})
    return values


def _differs(designed: dict[str, Any], actual: dict[str, Any]) -> list[str]:
    order = int(designed.get("order", actual.get("order", 0)))
    keys = ["order"] + [f"a{i}" for i in range(order)] + [f"b{i}" for i in range(order)]
    out = []
    for key in keys:
        want, have = float(designed.get(key, 0.0)), float(actual.get(key, 0.0))
        if not math.isclose(want, have, rel_tol=1e-9, abs_tol=1e-12):
            out.append(key)
    return out


def mismatch_warnings(scenario: Scenario, presets: dict[str, str] | None = None,
                      overrides: dict[str, Any] | None = None) -> list[str]:
    """One warning per controller whose ``[design]`` plant differs from the run's plant (see the module docstring)."""
    presets, overrides = dict(presets or {}), dict(overrides or {})
    chosen = {name: c.preset for name, c in scenario.components.items()}
    chosen.update(presets)
    warnings = []
    for name, component in scenario.components.items():
        if component.fmu not in KEPT or chosen.get(name) is None:
            continue
        try:
            label, data = _read(chosen[name])
        except PresetError:
            continue
        design = data.get("design")
        plant = _plant_of(scenario, name)
        if not isinstance(design, dict) or not isinstance(design.get("plant"), dict) or plant is None:
            continue
        if design.get("fmu", component.fmu) != component.fmu:
            continue
        try:
            actual = _plant_values(scenario, plant, chosen.get(plant), overrides)
        except PresetError:
            continue
        differs = _differs(design["plant"], actual)
        if not differs:
            continue
        table, kept = KEPT[component.fmu]
        try:
            values = load_preset(chosen[name], table)
        except PresetError:
            values = {}
        kept_text = ", ".join(f"{k} = {values[k]:g}" for k in kept
                              if k in values and not isinstance(values[k], bool) and f"{name}.{k}" not in overrides)
        source = design.get("plant_source", "?")
        compared = ", ".join(f"{k} {float(design['plant'].get(k, 0.0)):g} -> {float(actual.get(k, 0.0)):g}"
                             for k in differs)
        plant_arg = chosen.get(plant) or "PLANT.toml"
        warnings.append(
            f"controller '{name}' ({component.fmu}, preset {chosen[name]}) keeps {kept_text}, designed for the "
            f"plant {source}, but this run's plant '{plant}' differs ({compared}); fix: tcpa-fmi design "
            f"{plant_arg} --controller {design.get('kind', KIND[component.fmu])} -o {name}.toml, then "
            f"--preset {name}={name}.toml")
    return warnings
