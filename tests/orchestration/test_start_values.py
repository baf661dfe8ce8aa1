"""The one resolver of start values and events (orchestration/start_values.py): preset < scenario < case <
``--set``, relative events against the case's own value, and run, sweep, export-fmu and export-ssp setting the
same values on the FMUs for the same case and options."""

from __future__ import annotations

import math
import tomllib

import pytest

from tcpa_fmi.orchestration import api
from tcpa_fmi.orchestration.errors import OverrideError, ScenarioError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import find_case, load_scenario, parse_scenario
from tcpa_fmi.orchestration.ssp import fmpy_parameter_set
from tcpa_fmi.orchestration.start_values import StartValues, interfaces_from_tables, with_options
from tcpa_fmi.orchestration.sweeps import SweepOptionError
from tcpa_fmi.presets import load_preset

CASE = "controller-PI-AW_amplitude-1"
OPTIONS = {"set": {"controller.Kp": 37.5, "plant.b0": 101.25}, "presets": {"plant": "ch3_2"}}
"""Kp [V/%] and b0 off the thesis values, so a command that dropped them would run another loop."""


def _layered(tmp_path, event: str = ""):
    """A ch3_2_step variant: b0 from the preset, the scenario (1.0), the case axis ``b0`` (2.0 in ``high``)."""
    data = tomllib.loads(load_scenario("ch3_2_step").path.read_text(encoding="utf-8"))
    data["components"]["plant"]["parameters"] = {"b0": 1.0, "y0": 0.5}
    data["axes"] = {"b0": {"scenario": {"controller.Kp": 80.0}, "high": {"plant.b0": 2.0, "plant.a0": 0.25}}}
    data.update(claims=[], figures=[])
    if event:
        data["events"] = [tomllib.loads(event)]
    return parse_scenario(tmp_path / "layered.toml", data)


def _resolve(scenario, case_name):
    resolver = StartValues(scenario, interfaces_from_tables(scenario))
    return resolver.resolve(find_case(scenario, case_name))


def test_each_level_overrides_the_one_below(tmp_path):
    scenario = _layered(tmp_path)
    preset = load_preset("ch3_2", "plant")
    low = _resolve(scenario, "b0-scenario")
    assert low.values["plant"]["a0"] == preset["a0"] and low.source("plant.a0") == "preset ch3_2 [plant]"
    assert preset["b0"] != 1.0 and low.values["plant"]["b0"] == 1.0  # the scenario over the preset
    assert low.source("plant.b0") == "components.plant.parameters"
    high = _resolve(scenario, "b0-high")
    assert high.values["plant"]["b0"] == 2.0 and high.source("plant.b0") == "case b0-high"  # the case over it
    assert high.values["plant"]["y0"] == 0.5  # what the case does not set stays the scenario's
    top = _resolve(with_options(scenario, overrides={"plant.b0": 3.0}), "b0-high")
    assert top.values["plant"]["b0"] == 3.0 and top.source("plant.b0") == "--set"  # --set over the case
    assert top.values["plant"]["a0"] == 0.25 and top.source("plant.a0") == "case b0-high"
    own = tmp_path / "own.toml"
    own.write_text("[plant]\norder = 1\na0 = 0.75\nb0 = 9.0\n", encoding="utf-8")
    replaced = _resolve(with_options(scenario, presets={"plant": str(own)}), "b0-scenario")
    assert replaced.values["plant"]["a0"] == 0.75  # --preset replaces the preset ...
    assert replaced.values["plant"]["b0"] == 1.0  # ... and the scenario's own values still apply over it
    assert replaced.source("plant.a0") == f"preset {own} [plant]"


def test_a_relative_event_follows_the_cases_own_value(tmp_path):
    scenario = _layered(tmp_path, 'time = 2.0\nset = { "plant.a0" = { scale = 0.5 }, "plant.b0" = { scale = 4.0 } }')
    preset = load_preset("ch3_2", "plant")
    assert _resolve(scenario, "b0-scenario").events[0].values == {"plant.a0": 0.5 * preset["a0"], "plant.b0": 4.0}
    assert _resolve(scenario, "b0-high").events[0].values == {"plant.a0": 0.125, "plant.b0": 8.0}  # the case's
    overridden = with_options(scenario, overrides={"plant.b0": 3.0})
    assert _resolve(overridden, "b0-high").events[0].values == {"plant.a0": 0.125, "plant.b0": 12.0}


def test_the_fmus_receive_the_relative_event_of_their_case(fmu_dir, tmp_path):
    """Read back from the plant FMU after the run: a0 and b0 are the event's values of that case."""
    scenario = _layered(tmp_path, 'time = 2.0\nset = { "plant.a0" = { scale = 0.5 }, "plant.b0" = { scale = 4.0 } }')
    with Master(with_options(scenario, overrides={"plant.b0": 3.0}), fmu_dir) as master:
        master.run_case(find_case(master.scenario, "b0-high"), stop_time=2.5)
        plant = master._instances["plant"]
        refs = [plant.variables[name].valueReference for name in ("a0", "b0")]
        assert plant.fmu.getReal(refs) == [0.125, 12.0]


def _received(master: Master) -> dict[str, dict[str, object]]:
    """Every non-String start value of the plan, read back from the FMUs that took it (after a run)."""
    out = {}
    for entry in master.plan(find_case(master.scenario, CASE)).components:
        fmu = master._instances[entry.name].fmu
        getters = {"R": fmu.getReal, "I": fmu.getInteger, "B": fmu.getBoolean}
        out[entry.name] = {s.variable: getters[s.type]([s.vr])[0] for s in entry.starts if s.type in getters}
    return out


def test_run_sweep_export_fmu_and_export_ssp_set_the_same_start_values(fmu_dir, tmp_path):
    scenario = with_options(load_scenario("ch3_2_step"), OPTIONS["presets"], OPTIONS["set"])
    with Master(scenario, fmu_dir) as master:
        master.run_case(find_case(scenario, CASE), stop_time=0.01)
        received = _received(master)
    assert received["controller"]["Kp"] == 37.5 and received["plant"]["b0"] == 101.25
    assert received["controller"]["anti_windup"] == 1  # the case's setting (fmi2True) over the preset's

    exported = api.export_fmu("ch3_2_step", tmp_path / "loop.fmu", case=CASE, platforms=["host"],
                              fmu_dir=fmu_dir, **OPTIONS)
    plan = {c.name: {s.variable: s.value for s in c.starts if s.type != "S"} for c in exported.plan.components}
    assert plan == received

    ssp = api.export_ssp("ch3_2_step", tmp_path / "case.ssp", case=CASE, fmu_dir=fmu_dir, **OPTIONS)
    bound = {p.name: p.value for p in fmpy_parameter_set(ssp.path).parameters}
    flat = {f"{c}.{v}": value for c, values in received.items() for v, value in values.items()}
    assert {k: bound[k] for k in flat} == flat

    run = api.run("ch3_2_step", cases=[CASE], fmu_dir=fmu_dir, **OPTIONS)
    swept = api.sweep("ch3_2_step", ["reference.period=uniform:1,2"], 1, cases=[CASE], out=tmp_path / "sweep",
                      workers=1, fmu_dir=fmu_dir, **OPTIONS)
    row = swept.rows[0]
    assert not row["error"]
    assert {k: row["metrics"][k] for k in run.metrics[CASE]} == run.metrics[CASE]  # the same loop, bit for bit (a step ignores its period)
    plain = api.run("ch3_2_step", cases=[CASE], fmu_dir=fmu_dir)
    assert plain.metrics[CASE]["overshoot_pct"] != run.metrics[CASE]["overshoot_pct"]  # the options matter


def test_an_override_of_an_unknown_parameter_names_the_option_and_the_value(fmu_dir, tmp_path):
    for command in (lambda **o: api.run("ch3_2_step", cases=[CASE], fmu_dir=fmu_dir, **o),
                    lambda **o: api.export_fmu("ch3_2_step", tmp_path / "x.fmu", fmu_dir=fmu_dir, **o),
                    lambda **o: api.export_ssp("ch3_2_step", tmp_path / "x.ssp", fmu_dir=fmu_dir, **o),
                    lambda **o: api.sweep("ch3_2_step", ["plant.b0=pct:5"], 1, out=tmp_path / "s", workers=1,
                                          fmu_dir=fmu_dir, **o)):
        with pytest.raises(OverrideError, match=r"--set plant\.nope=2\.5: FMU TcpaPlant has no variable 'nope'"):
            command(set={"plant.nope": 2.5})
        with pytest.raises(OverrideError, match=r"--set pump\.Kp=1\.0: unknown component 'pump' of scenario "
                                                r"ch3_2_step \(.*ch3_2_step\.toml"):
            command(set={"pump.Kp": 1.0})
    assert not any(tmp_path.iterdir())  # nothing written


def test_a_sweep_refuses_to_draw_a_value_set_fixes(fmu_dir, tmp_path):
    with pytest.raises(SweepOptionError, match=r"plant\.b0=pct:5.*--set plant\.b0 fixes"):
        api.sweep("ch3_2_step", ["plant.b0=pct:5"], 1, set={"plant.b0": 90.0}, out=tmp_path, workers=1,
                  fmu_dir=fmu_dir)


def test_a_relative_event_without_a_numeric_start_names_the_field(tmp_path):
    scenario = _layered(tmp_path, 'time = 2.0\nset = { "plant.a0" = { scale = 0.5 } }')
    with pytest.raises(ScenarioError, match=r"layered\.toml: events\[0\]\.set\.plant\.a0 = \{'scale': 0\.5\}: .*"
                                            r"start value is 'x' \(from --set\)"):
        _resolve(with_options(scenario, overrides={"plant.a0": "x"}), "b0-scenario")
    assert math.isclose(_resolve(scenario, "b0-high").events[0].values["plant.a0"], 0.125)
