"""No silent mismatch: a controller designed for one plant, run on another.

A controller preset with a ``[design]`` table (written by ``tcpa-fmi design``; the thesis presets
``ch3_3``, ``ch3_4`` and ``ch4_2`` carry one too) records the plant coefficients its model-based
parameters were designed for (the DOB's nominal model, the IMC's model, the Pid2Dof's model, a
designed PI's gains).  When the plant of a run differs by value, :func:`mismatch_warnings` returns
one message per controller naming it, the parameters it keeps and the ``tcpa-fmi design`` command
that fixes it.  The run's plant is what the master sets: the FMU's own start values (its default
preset), the component's preset (``--preset``), the scenario's parameters and ``--set``.

- ``PiController``, ``DobPiController``, ``ImcController``: the ``TcpaPlant`` fed back to the
  controller's ``y``, compared coefficient by coefficient (order, a0.., b0..) with ``[design.plant]``.
- ``Pid2Dof``: the antagonistic pair of ``ch4_2*`` (``controller.v1 -> force1.v``, ``force1.f ->
  mechanics.f1``, ``controller.v2 -> force2.v``, ``force2.f -> mechanics.f2``, ``mechanics.y ->
  controller.y``).  Its plant is no table of its own: each element's voltage model
  G_OL,i = G_VF,i G_FY,m / elements is composed from the force and mechanics values
  (:func:`tcpa_fmi.synthesis.pair.element_model`; G_VY/2 for ``ch4_2``) and compared, as a transfer
  function, with the ``[design.plant]`` model b0/(s^2 + a1 s + a0).  A ``[design]`` table may name
  ``benches``: presets holding ``[force]`` and ``[mechanics]`` the design is meant to be tried on
  (``ch4_2``'s names ``ch4_2_bench``, the virtual bench of ``ch4_2_2dof``, which differs from the
  identified model on purpose, as a device differs from its model); a run whose pair is one of them
  is not a mismatch.

The virtual lab plant (``TcpaLabPlant``) has no coefficients to compare and is not compared.
"""

from __future__ import annotations

import math
from typing import Any

from tcpa_fmi.orchestration.scenario import Scenario
from tcpa_fmi.synthesis.pair import ElementModel, element_model
from tcpa_fmi.errors import PresetError
from tcpa_fmi.presets import load_preset, read_preset

KEPT = {"PiController": ("pi", ("Kp", "Ki")), "DobPiController": ("dob", ("a", "b", "Tc", "Kp", "Ki")),
        "ImcController": ("imc", ("a0", "a1", "a2", "b0", "lambda")), "Pid2Dof": ("pid2dof", ("b0", "a1", "a0"))}
"""Controller FMU -> (preset table, the parameters a design sets)."""
KIND = {"PiController": "pi-aw", "DobPiController": "dob", "ImcController": "imc", "Pid2Dof": "pid2dof"}
PAIR_WIRING = {"v1": "f1", "v2": "f2"}
"""Pid2Dof voltage output -> the mechanics force input its element drives."""


def _source_of(scenario: Scenario, target: str) -> str | None:
    return next((source for source, t in scenario.connections if t == target), None)


def _targets_of(scenario: Scenario, source: str) -> list[str]:
    return [t for s, t in scenario.connections if s == source]


def _plant_of(scenario: Scenario, controller: str) -> str | None:
    source = _source_of(scenario, f"{controller}.y")
    if source is None:
        return None
    name = source.split(".")[0]
    return name if scenario.components[name].fmu == "TcpaPlant" else None


def _pair_of(scenario: Scenario, controller: str) -> tuple[dict[str, str], str] | None:
    """({"v1": force component, "v2": ...}, mechanics component) of a Pid2Dof wired as ``ch4_2*``, else None."""
    source = _source_of(scenario, f"{controller}.y")
    if source is None or source.split(".")[1] != "y":
        return None
    mechanics = source.split(".")[0]
    if scenario.components[mechanics].fmu != "AntagonisticMechanics":
        return None
    forces = {}
    for output, force_input in PAIR_WIRING.items():
        driven = [t.split(".")[0] for t in _targets_of(scenario, f"{controller}.{output}")]
        if len(driven) != 1 or scenario.components[driven[0]].fmu != "TcpaForce" \
                or f"{mechanics}.{force_input}" not in _targets_of(scenario, f"{driven[0]}.f"):
            return None
        forces[output] = driven[0]
    return forces, mechanics


def _values(scenario: Scenario, name: str, preset: str | None, overrides: dict[str, Any]) -> dict[str, Any]:
    """The start values the master sets on component ``name`` before any case: the FMU's defaults (its
    default preset), then what the one resolver gives (preset, parameters, ``--set``)."""
    from tcpa_fmi.fmu.interfaces import load
    from tcpa_fmi.orchestration.scenario import Case
    from tcpa_fmi.orchestration.start_values import StartValues, interfaces_from_tables, with_options

    default, table = load(scenario.components[name].fmu).preset
    values: dict[str, Any] = dict(load_preset(default, table))
    own = {k: v for k, v in overrides.items() if k.partition(".")[0] == name}
    scenario = with_options(scenario, {name: preset} if preset is not None else None, own)
    before_any_case = Case(name="", labels={}, settings={})
    values.update(StartValues(scenario, interfaces_from_tables(scenario)).resolve(before_any_case).values[name])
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


def _designed_model(plant: dict[str, Any]) -> ElementModel | None:
    """The ``[design.plant]`` model of a Pid2Dof: ``b0, a1, a0`` ([pid2dof] or composed), or a [plant] of order 2."""
    if "order" in plant:
        if int(plant["order"]) != 2:
            return None
        num = tuple(float(plant.get(k, 0.0)) for k in ("b1", "b0"))
        return ElementModel(num[1:] if num[0] == 0.0 else num,
                            (1.0, float(plant.get("a1", 0.0)), float(plant.get("a0", 0.0))))
    if not all(k in plant for k in ("b0", "a1", "a0")):
        return None
    return ElementModel((float(plant["b0"]),), (1.0, float(plant["a1"]), float(plant["a0"])))


def _pair_models(force: dict[str, dict[str, Any]], mechanics: dict[str, Any]) -> dict[str, ElementModel | None]:
    """Voltage model per Pid2Dof output (None: the element does not act, ``elements = 1`` for v2)."""
    elements = int(mechanics.get("elements", 2))
    return {output: (element_model(force[output], mechanics, elements)
                     if output == "v1" or elements == 2 else None) for output in PAIR_WIRING}


def _bench_models(bench: str) -> dict[str, ElementModel | None] | None:
    try:
        force, mechanics = load_preset(bench, "force"), load_preset(bench, "mechanics")
    except PresetError:
        return None
    return _pair_models({output: force for output in PAIR_WIRING}, mechanics)


def _same(models: dict[str, ElementModel | None], other: dict[str, ElementModel | None]) -> bool:
    return all((models[k] is None) == (other[k] is None) and (models[k] is None or models[k].equals(other[k]))
               for k in PAIR_WIRING)


def _pair_comparison(design_model: ElementModel, models: dict[str, ElementModel | None],
                     forces: dict[str, str], mechanics: str) -> str:
    """What differs, as ``b0 3.19045 -> 2.92883, ...`` or per element."""
    acting = [m for m in models.values() if m is not None]
    if len(acting) == len(models) and all(m.equals(acting[0]) for m in acting) and acting[0].second_order \
            and design_model.second_order:
        want, have = design_model.coefficients(), acting[0].coefficients()
        return "G_OL = G_VF G_FY/elements of each element: " + ", ".join(
            f"{k} {want[k]:g} -> {have[k]:g}" for k in want
            if not math.isclose(want[k], have[k], rel_tol=1e-9, abs_tol=1e-12))
    parts = []
    for output, model in models.items():
        if model is None:
            parts.append(f"{output} ({forces[output]}) does not act: {mechanics}.elements = 1")
        elif not model.equals(design_model):
            parts.append(f"G_OL = G_VF G_FY/elements of {output} ({forces[output]}) = {model.text()}")
    return "; ".join(parts) + f"; designed for G_OL = {design_model.text()}"


def _warning(name: str, fmu: str, preset: str, kept: list[str], source: str, what: str, compared: str,
             plant_arg: str, kind: str) -> str:
    return (f"controller '{name}' ({fmu}, preset {preset}) keeps {', '.join(kept)}, designed for the plant "
            f"{source}, but this run's {what} differs ({compared}); fix: tcpa-fmi design {plant_arg} "
            f"--controller {kind} -o {name}.toml, then --preset {name}={name}.toml")


def mismatch_warnings(scenario: Scenario, presets: dict[str, str] | None = None,
                      overrides: dict[str, Any] | None = None) -> list[str]:
    """One warning per controller whose ``[design]`` plant differs from the run's plant (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    presets : dict, optional
        ``--preset`` component -> preset name or file (replacing the scenario's).
    overrides : dict, optional
        ``--set`` ``"component.variable"`` -> value.

    Returns
    -------
    list of str
        The warnings (empty: every controller runs on the plant it was designed for).
    """
    presets, overrides = dict(presets or {}), dict(overrides or {})
    chosen = {name: c.preset for name, c in scenario.components.items()}
    chosen.update(presets)
    warnings = []
    for name, component in scenario.components.items():
        if component.fmu not in KEPT or chosen.get(name) is None:
            continue
        try:
            _, data = read_preset(chosen[name])
        except PresetError:
            continue
        design = data.get("design")
        if not isinstance(design, dict) or not isinstance(design.get("plant"), dict):
            continue
        if design.get("fmu", component.fmu) != component.fmu:
            continue
        table, kept = KEPT[component.fmu]
        try:
            values = load_preset(chosen[name], table)
        except PresetError:
            values = {}
        kept_text = [f"{k} = {values[k]:g}" for k in kept
                     if k in values and not isinstance(values[k], bool) and f"{name}.{k}" not in overrides]
        kind = design.get("kind", KIND[component.fmu])
        source = design.get("plant_source", "?")
        try:
            if component.fmu == "Pid2Dof":
                found = _pair_warning(scenario, name, design, chosen, overrides)
            else:
                found = _plant_warning(scenario, name, design, chosen, overrides)
        except PresetError:
            continue
        if found is not None:
            what, compared, plant_arg = found
            warnings.append(_warning(name, component.fmu, chosen[name], kept_text, source, what, compared,
                                     plant_arg, kind))
    return warnings


def _plant_warning(scenario: Scenario, name: str, design: dict[str, Any], chosen: dict[str, str | None],
                   overrides: dict[str, Any]) -> tuple[str, str, str] | None:
    """(what, the differences, the plant argument of the fix) of a TcpaPlant-fed controller, None if the same."""
    plant = _plant_of(scenario, name)
    if plant is None:
        return None
    actual = _values(scenario, plant, chosen.get(plant), overrides)
    differs = _differs(design["plant"], actual)
    if not differs:
        return None
    compared = ", ".join(f"{k} {float(design['plant'].get(k, 0.0)):g} -> {float(actual.get(k, 0.0)):g}"
                         for k in differs)
    plant_arg = chosen.get(plant) if chosen.get(plant) and not _set_on((plant,), overrides) else "PLANT.toml"
    return f"plant '{plant}'", compared, plant_arg


def _pair_warning(scenario: Scenario, name: str, design: dict[str, Any], chosen: dict[str, str | None],
                  overrides: dict[str, Any]) -> tuple[str, str, str] | None:
    """The same for a Pid2Dof on the antagonistic pair (see the module docstring)."""
    pair = _pair_of(scenario, name)
    designed = _designed_model(design["plant"])
    if pair is None or designed is None:
        return None
    forces, mechanics = pair
    force = {output: _values(scenario, f, chosen.get(f), overrides) for output, f in forces.items()}
    models = _pair_models(force, _values(scenario, mechanics, chosen.get(mechanics), overrides))
    if _same(models, {output: designed for output in PAIR_WIRING}):
        return None
    for bench in design.get("benches", []):
        bench_models = _bench_models(bench)
        if bench_models is not None and _same(models, bench_models):
            return None
    parts = (*forces.values(), mechanics)
    used = {chosen.get(c) for c in parts}
    plant_arg = used.pop() if len(used) == 1 and None not in used and not _set_on(parts, overrides) else "PAIR.toml"
    what = f"antagonistic pair '{forces['v1']}', '{forces['v2']}', '{mechanics}'"
    return what, _pair_comparison(designed, models, forces, mechanics), plant_arg


def _set_on(components, overrides: dict[str, Any]) -> bool:
    """True if ``--set`` changes one of ``components`` (its preset is then not the run's plant)."""
    return any(key.split(".")[0] in components for key in overrides)
