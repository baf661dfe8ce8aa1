"""TcpaPlant, Reference and PiController FMUs against the FMU contract (SPEC 5) and the in-process models."""

from __future__ import annotations

import ctypes
import json
import math
import os
import shutil
import subprocess
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from tcpa_fmi import signals
from tcpa_fmi.controllers import pi
from tcpa_fmi.models import hammerstein
from tcpa_fmi.presets import load_preset

H = 0.001
FOUNDATION = ("TcpaPlant", "Reference", "PiController")

EXPECTED_UNITS = {
    "TcpaPlant": {"v": "V", "d": "V2", "y": "%", "u": "V2", "y0": "%"},
    "PiController": {"r": "%", "y": "%", "v": "V", "u": "V2", "u_c": "V2", "Kp": "V2/%", "Ki": "V2/(%.s)",
                     "u_min": "V2", "u_max": "V2", "integral": "%.s"},
    "Reference": {"r": "%", "offset": "%", "amplitude": "%", "start_time": "s", "period": "s",
                  "frequency": "Hz", "phase": "rad", "amplitude2": "%", "frequency2": "Hz", "hold": "s"},
}


# -- helpers ---------------------------------------------------------------------------


class Instance:
    """One FMU instance on a shared extraction, with its log captured."""

    def __init__(self, unzipdir: str, md, name: str = "inst", start: dict[str, Any] | None = None,
                 initialize: bool = True):
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.messages: list[str] = []
        self.callbacks = self._callbacks()
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.set(start or {})
        self.time_index = 0
        if initialize:
            self.initialize()

    def _callbacks(self) -> fmi2CallbackFunctions:
        def log(env, instance_name, status, category, message):
            self.messages.append(message.decode(errors="replace") if message else "")

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(callbacks))
        return callbacks

    def initialize(self) -> None:
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, values: dict[str, Any]) -> None:
        for name, value in values.items():
            var = self.vars[name]
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif var.type == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                self.fmu.setString(vr, [str(value)])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vars[n].valueReference for n in names])

    def step(self) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time_index * H, communicationStepSize=H)
        self.time_index += 1

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()


@pytest.fixture(scope="module")
def extracted(fmu_dir):
    """{name: (unzipdir, model description)} for the three foundation FMUs, extracted once."""
    out = {}
    for name in FOUNDATION:
        path = fmu_dir / f"{name}.fmu"
        out[name] = (extract(str(path)), read_model_description(str(path)))
    yield out
    for unzipdir, _ in out.values():
        shutil.rmtree(unzipdir, ignore_errors=True)


@pytest.fixture
def make(extracted):
    """Factory of FMU instances, all closed at teardown."""
    made = []

    def factory(name: str, start: dict[str, Any] | None = None, instance_name: str = "inst",
                initialize: bool = True) -> Instance:
        unzipdir, md = extracted[name]
        inst = Instance(unzipdir, md, instance_name, start, initialize)
        made.append(inst)
        return inst

    yield factory
    for inst in made:
        inst.close()


def plant_params(**changes) -> hammerstein.HammersteinParams:
    values = load_preset("ch3_2", "plant")
    values.pop("fit_pct", None)
    values.update(changes)
    return hammerstein.HammersteinParams(**values)


def pi_params(**changes) -> pi.PiParams:
    values = load_preset("ch3_2", "pi")
    values.update(changes)
    return pi.PiParams(**values)


def ref_params(**changes) -> signals.ReferenceParams:
    values = load_preset("ch3_2", "reference")
    values.update(changes)
    return signals.ReferenceParams(**values)


def voltage_sequence(n: int) -> np.ndarray:
    t = np.arange(n) * H
    return np.clip(3.0 + 4.0 * np.sin(2 * np.pi * 1.3 * t) + 2.0 * (t > 0.4), 0.0, 10.0)


def plant_in_process(params, v, d=0.0, switch: tuple[int, dict] | None = None):
    system = hammerstein.discretize(params, H)
    x = hammerstein.initial_state(params, system)
    rows = []
    for k, vk in enumerate(v):
        if switch is not None and k == switch[0]:
            params = hammerstein.HammersteinParams(**{**params.__dict__, **switch[1]})
            system = hammerstein.discretize(params, H)
        u = hammerstein.joule_input(float(vk), d)
        rows.append((system.output(x), u))
        x = system.step(x, u)
    return np.array(rows)


def plant_fmu(inst: Instance, v, d=0.0, switch: tuple[int, dict] | None = None):
    inst.set({"d": d})
    rows = []
    for k, vk in enumerate(v):
        if switch is not None and k == switch[0]:
            inst.set(switch[1])
        inst.set({"v": float(vk)})
        rows.append(inst.get("y", "u"))
        inst.step()
    return np.array(rows)


def pi_in_process(params, r, y, switch: tuple[int, dict] | None = None):
    integral = 0.0
    rows = []
    for k, (rk, yk) in enumerate(zip(r, y)):
        if switch is not None and k == switch[0]:
            params = pi.PiParams(**{**params.__dict__, **switch[1]})
        out = pi.pi_output(params, integral, float(rk), float(yk))
        rows.append((out.v, out.u, out.u_c))
        integral = pi.pi_update(params, integral, out, float(rk), float(yk), H)
    return np.array(rows)


def pi_fmu(inst: Instance, r, y, switch: tuple[int, dict] | None = None):
    rows = []
    for k, (rk, yk) in enumerate(zip(r, y)):
        if switch is not None and k == switch[0]:
            inst.set(switch[1])
        inst.set({"r": float(rk), "y": float(yk)})
        rows.append(inst.get("v", "u", "u_c"))
        inst.step()
    return np.array(rows)


def controller_inputs(n: int):
    """r, y sequences that drive u through both limits and the linear range."""
    t = np.arange(n) * H
    r = np.where(t < 0.5, 3.0, np.where(t < 1.0, 0.0, 0.8))
    y = 0.6 * (1 - np.exp(-t / 0.3)) + 0.05 * np.sin(2 * np.pi * 2 * t)
    return r, y


# -- model description -----------------------------------------------------------------


@pytest.mark.parametrize("name", FOUNDATION, ids=FOUNDATION)
def test_validate_fmu_reports_no_problems(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", FOUNDATION, ids=FOUNDATION)
def test_default_experiment_step_is_1ms(extracted, name):
    md = extracted[name][1]
    assert md.defaultExperiment is not None
    assert float(md.defaultExperiment.stepSize) == 0.001


@pytest.mark.parametrize("name", FOUNDATION, ids=FOUNDATION)
def test_every_variable_is_described_and_physical_reals_have_units(extracted, name):
    md = extracted[name][1]
    variables = {v.name: v for v in md.modelVariables}
    for var in md.modelVariables:
        assert var.description and var.description.strip(), f"{name}.{var.name} has no description"
        if var.type == "Real" and var.description.endswith("]"):
            stated = var.description.rsplit("[", 1)[1][:-1]
            assert var.unit == stated, f"{name}.{var.name}: description says [{stated}], unit = {var.unit!r}"
    for var_name, unit in EXPECTED_UNITS[name].items():
        assert variables[var_name].unit == unit, f"{name}.{var_name}: unit {variables[var_name].unit!r} != {unit!r}"
        assert f"[{unit}]" in variables[var_name].description
    defined = {u.name for u in md.unitDefinitions}
    assert {v.unit for v in md.modelVariables if v.unit} <= defined


def test_plant_output_dependencies(extracted):
    md = extracted["TcpaPlant"][1]
    deps = {o.variable.name: sorted(d.name for d in o.dependencies) for o in md.outputs}
    assert deps["y"] == []
    assert deps["u"] == ["d", "v"]


def test_controller_outputs_depend_on_r_and_y(extracted):
    md = extracted["PiController"][1]
    deps = {o.variable.name: sorted(d.name for d in o.dependencies) for o in md.outputs}
    assert deps == {"v": ["r", "y"], "u": ["r", "y"], "u_c": ["r", "y"]}


@pytest.mark.parametrize(
    "name, parameters",
    [
        ("TcpaPlant", {"Kp": None}),
        ("PiController", load_preset("ch3_2", "pi")),
        ("Reference", load_preset("ch3_2", "reference")),
    ],
    ids=["TcpaPlant", "PiController", "Reference"],
)
def test_parameter_start_values_are_the_thesis_preset(extracted, name, parameters):
    md = extracted[name][1]
    if name == "TcpaPlant":
        parameters = {k: v for k, v in load_preset("ch3_2", "plant").items() if k != "fit_pct"}
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    for key, value in parameters.items():
        if isinstance(value, bool):
            assert starts[key] in ("true", "false") and (starts[key] == "true") == value, key
        elif isinstance(value, str):
            assert starts[key] == value, key
        else:
            assert float(starts[key]) == float(value), key


# -- FMU equals the in-process model ---------------------------------------------------


@pytest.mark.parametrize(
    "changes, d",
    [({}, 0.0), ({}, 2.5), ({"order": 1, "a0": 0.1399, "b0": 0.09062, "a1": 0.0, "a2": 0.0}, 0.0),
     ({"y0": 2.0}, 0.0)],
    ids=["ch3_2", "ch3_2-disturbance", "ch3_3_standing", "ch3_2-y0"],
)
def test_plant_fmu_equals_in_process_model(make, changes, d):
    v = voltage_sequence(1500)
    inst = make("TcpaPlant", changes)
    got = plant_fmu(inst, v, d)
    want = plant_in_process(plant_params(**changes), v, d)
    assert np.abs(want[:, 0]).max() > 0.1
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize("anti_windup", [False, True], ids=["PI", "PI-AW"])
def test_controller_fmu_equals_in_process_model_including_saturation(make, anti_windup):
    r, y = controller_inputs(1500)
    inst = make("PiController", {"anti_windup": anti_windup})
    got = pi_fmu(inst, r, y)
    want = pi_in_process(pi_params(anti_windup=anti_windup), r, y)
    u_c = want[:, 2]
    assert (u_c > 100).any() and (u_c < 0).any() and ((u_c > 0) & (u_c < 100)).any(), "inputs must hit both limits"
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


REFERENCE_CASES = {
    "step": {"kind": "step", "offset": 0.5, "amplitude": 2.0, "start_time": 0.25},
    "pulse": {"kind": "pulse", "offset": 1.0, "amplitude": 5.0, "start_time": 0.1, "period": 0.2, "duty": 0.5},
    "sine": {"kind": "sine", "offset": 4.0, "amplitude": 2.0, "start_time": 0.0, "frequency": 3.0, "phase": 0.3},
    "composite": {"kind": "composite", "offset": 4.0, "amplitude": 1.0, "start_time": 0.05, "frequency": 2.0,
                  "amplitude2": 0.5, "frequency2": 5.0},
    "multistep": {"kind": "multistep", "offset": 0.0, "start_time": 0.1, "levels": "2 4 6 4 2", "hold": 0.15},
}


@pytest.mark.parametrize("kind", list(REFERENCE_CASES), ids=list(REFERENCE_CASES))
def test_reference_fmu_equals_in_process_signal(make, kind):
    values = REFERENCE_CASES[kind]
    inst = make("Reference", values)
    params = ref_params(**values)
    n = 1200
    got, want = [], []
    for k in range(n):
        got.append(inst.get("r")[0])
        want.append(signals.reference_value(params, round(k * H, 9)))
        inst.step()
    got, want = np.array(got), np.array(want)
    assert np.ptp(want) > 0.5
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


# -- several instances, tunable parameters ---------------------------------------------


def test_two_plant_instances_coexist_with_own_parameters(make):
    v = voltage_sequence(800)
    slow = {"order": 1, "a0": 0.1399, "b0": 0.09062, "a1": 0.0, "a2": 0.0}
    a, b = make("TcpaPlant", {}, "plant_a"), make("TcpaPlant", slow, "plant_b")
    got_a, got_b = [], []
    for vk in v:
        a.set({"v": float(vk)})
        b.set({"v": float(vk) / 2})
        got_a.append(a.get("y", "u"))
        got_b.append(b.get("y", "u"))
        a.step()
        b.step()
    np.testing.assert_allclose(got_a, plant_in_process(plant_params(), v), rtol=0, atol=1e-9)
    np.testing.assert_allclose(got_b, plant_in_process(plant_params(**slow), v / 2), rtol=0, atol=1e-9)


def test_two_controller_instances_coexist_with_own_parameters(make):
    r, y = controller_inputs(800)
    a = make("PiController", {"anti_windup": True}, "pi_a")
    b = make("PiController", {"anti_windup": False, "Kp": 30.0, "Ki": 5.0}, "pi_b")
    got_a, got_b = [], []
    for rk, yk in zip(r, y):
        a.set({"r": float(rk), "y": float(yk)})
        b.set({"r": float(rk), "y": float(yk)})
        got_a.append(a.get("v", "u", "u_c"))
        got_b.append(b.get("v", "u", "u_c"))
        a.step()
        b.step()
    np.testing.assert_allclose(got_a, pi_in_process(pi_params(anti_windup=True), r, y), rtol=0, atol=1e-9)
    np.testing.assert_allclose(got_b, pi_in_process(pi_params(anti_windup=False, Kp=30.0, Ki=5.0), r, y),
                               rtol=0, atol=1e-9)


def test_two_reference_instances_coexist_with_own_parameters(make):
    pa, pb = REFERENCE_CASES["pulse"], REFERENCE_CASES["sine"]
    a, b = make("Reference", pa, "ref_a"), make("Reference", pb, "ref_b")
    got_a, got_b = [], []
    for _ in range(600):
        got_a.append(a.get("r")[0])
        got_b.append(b.get("r")[0])
        a.step()
        b.step()
    t = [round(k * H, 9) for k in range(600)]
    np.testing.assert_allclose(got_a, [signals.reference_value(ref_params(**pa), tk) for tk in t], atol=1e-9)
    np.testing.assert_allclose(got_b, [signals.reference_value(ref_params(**pb), tk) for tk in t], atol=1e-9)


def test_plant_coefficient_switch_takes_effect_at_once(make):
    v = np.full(1500, 6.0)
    standing = {"order": 1, "a0": 0.1399, "b0": 0.09062, "a1": 0.0, "a2": 0.0}
    switch = (700, {"a0": 0.3248, "b0": 0.07245})
    inst = make("TcpaPlant", standing)
    got = plant_fmu(inst, v, switch=switch)
    want = plant_in_process(plant_params(**standing), v, switch=switch)
    no_switch = plant_in_process(plant_params(**standing), v)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    # y at the switching sample is untouched (the state carries over), the step after it follows the new G
    assert got[700, 0] == pytest.approx(no_switch[700, 0], abs=1e-12)
    assert abs(got[701, 0] - no_switch[701, 0]) > 1e-7


def test_controller_gain_switch_takes_effect_at_once(make):
    r, y = np.full(600, 1.0), np.full(600, 0.7)
    switch = (300, {"Kp": 40.0})
    inst = make("PiController", {})
    got = pi_fmu(inst, r, y, switch=switch)
    want = pi_in_process(pi_params(), r, y, switch=switch)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    # at the switching sample itself u_c already uses the new Kp
    assert got[300, 2] == pytest.approx(40.0 * 0.3 + 20.0 * 300 * H * 0.3, rel=1e-12)


# -- invalid parameters and inputs -------------------------------------------------------


@pytest.mark.parametrize(
    "name, start, variable",
    [
        ("TcpaPlant", {"order": 4}, "order"),
        ("PiController", {"u_min": 50.0, "u_max": 10.0}, "u_max"),
        ("PiController", {"Kp": -1.0}, "Kp"),
        ("Reference", {"kind": "bogus"}, "kind"),
    ],
    ids=["plant-order-4", "pi-u_max-le-u_min", "pi-negative-Kp", "reference-bogus-kind"],
)
def test_invalid_parameters_fail_initialisation_and_log_the_variable(make, name, start, variable):
    inst = make(name, start, initialize=False)
    inst.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    log = " | ".join(inst.messages)
    assert variable in log and "invalid parameter" in log, log


@pytest.mark.parametrize("value", [math.nan, math.inf], ids=["nan", "inf"])
def test_non_finite_plant_input_is_rejected_naming_v(make, value):
    inst = make("TcpaPlant", {})
    with pytest.raises(FMICallException):
        inst.set({"v": value})
    log = " | ".join(inst.messages)
    assert "input v" in log and "not finite" in log, log


def test_invalid_parameter_via_master_gives_simulation_error_with_log(fmu_dir, tmp_path):
    from tcpa_fmi.orchestration.errors import SimulationError
    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.scenario import load_scenario

    scenario_path = tmp_path / "bad.toml"
    scenario_path.write_text(textwrap.dedent("""
        id = "bad"
        stop_time = 0.01
        connections = [["reference.r", "controller.r"], ["plant.y", "controller.y"], ["controller.v", "plant.v"]]
        [components.reference]
        fmu = "Reference"
        [components.controller]
        fmu = "PiController"
        [components.plant]
        fmu = "TcpaPlant"
    """), encoding="utf-8")
    scenario = load_scenario(scenario_path)
    with Master(scenario, fmu_dir, overrides={"plant.order": 4}) as master:
        with pytest.raises(SimulationError) as info:
            master.run_case(scenario.cases()[0])
    assert "order = 4" in str(info.value)


# -- the FMU runs from its file alone ----------------------------------------------------

ISOLATED_SCRIPT = textwrap.dedent('''
    import importlib.util, json, sys
    import numpy as np
    import fmpy

    assert importlib.util.find_spec("tcpa_fmi") is None, "tcpa_fmi importable outside the FMU"
    fmu_dir, out, names = sys.argv[1], sys.argv[2], sys.argv[3:]
    results = {"tcpa_fmi_files": []}
    for name in names:
        path = f"{fmu_dir}/{name}.fmu"
        if name == "TcpaPlant":
            v = np.array([(0.0, 3.0), (2.0, 3.0)], dtype=[("time", float), ("v", float)])
            res = fmpy.simulate_fmu(path, stop_time=2.0, step_size=0.001, output_interval=0.001, input=v,
                                    output=["y", "u"])
            results[name] = [res["time"].tolist(), res["y"].tolist(), res["u"].tolist()]
        elif name == "PiController":
            ry = np.array([(0.0, 2.0, 0.5), (2.0, 2.0, 0.5)], dtype=[("time", float), ("r", float), ("y", float)])
            res = fmpy.simulate_fmu(path, stop_time=2.0, step_size=0.001, output_interval=0.001, input=ry,
                                    output=["v", "u", "u_c"])
            results[name] = [res["time"].tolist(), res["v"].tolist(), res["u"].tolist(), res["u_c"].tolist()]
        else:
            res = fmpy.simulate_fmu(path, stop_time=2.0, step_size=0.001, output_interval=0.001,
                                    start_values={"kind": "pulse", "start_time": 0.0, "period": 1.0,
                                                  "amplitude": 3.0, "offset": 1.0}, output=["r"])
            results[name] = [res["time"].tolist(), res["r"].tolist()]
        # the FMU's private copy of the package (tcpa_fmi renamed _tcpa_fmi_<Name>_<hash>)
        bundled = [m.__file__ for k, m in sys.modules.items() if k.startswith(f"_tcpa_fmi_{name}_") and "." not in k]
        results["tcpa_fmi_files"].append(bundled[0] if len(bundled) == 1 else None)
    results["sys_path"] = sys.path
    with open(out, "w") as f:
        json.dump(results, f)
''')


def run_bare(bare_python: Path, fmu_dir: Path, tmp_path: Path, names: list[str]) -> dict:
    """Simulate the FMUs ``names`` one after the other with fmpy.simulate_fmu in one bare, isolated process."""
    repo = Path(__file__).resolve().parents[2]
    copies = tmp_path / "fmus"
    copies.mkdir()
    for name in names:
        shutil.copy2(fmu_dir / f"{name}.fmu", copies)
    (tmp_path / "run.py").write_text(ISOLATED_SCRIPT, encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    done = subprocess.run([str(bare_python), "-I", "run.py", str(copies), "out.json", *names], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    results = json.loads((tmp_path / "out.json").read_text())
    assert not any(str(repo) in p for p in results["sys_path"])
    for file in results["tcpa_fmi_files"]:
        assert file is not None and str(repo) not in file and "resources" in file, file
    return results


def check_bare_results(name: str, results: dict) -> None:
    """The bare-process outputs of FMU ``name`` equal the in-process model to 1e-9."""
    if name == "TcpaPlant":
        t, y, u = (np.array(a) for a in results[name])
        np.testing.assert_allclose(t, np.arange(2001) * H, atol=1e-12)
        want = plant_in_process(plant_params(), np.full(2001, 3.0))
        assert want[-1, 0] > 0.5
        np.testing.assert_allclose(y, want[:, 0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(u, 9.0, rtol=0, atol=1e-12)
    elif name == "PiController":
        _, v, u, u_c = (np.array(a) for a in results[name])
        want = pi_in_process(pi_params(), np.full(2001, 2.0), np.full(2001, 0.5))
        assert (want[:, 2] > 100).any()
        np.testing.assert_allclose(np.column_stack([v, u, u_c]), want, rtol=0, atol=1e-9)
    else:
        _, r = (np.array(a) for a in results[name])
        params = ref_params(kind="pulse", start_time=0.0, period=1.0, amplitude=3.0, offset=1.0)
        want = [signals.reference_value(params, round(k * H, 9)) for k in range(2001)]
        np.testing.assert_allclose(r, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", FOUNDATION, ids=FOUNDATION)
def test_fmu_runs_from_its_file_alone(bare_python, fmu_dir, tmp_path, name):
    check_bare_results(name, run_bare(bare_python, fmu_dir, tmp_path, [name]))


def test_fmus_run_one_after_another_in_one_bare_process(bare_python, fmu_dir, tmp_path):
    # fmpy.simulate_fmu deletes each FMU's extraction when done; the next tcpa-fmi FMU must still load
    names = ["TcpaPlant", "PiController", "Reference"]
    results = run_bare(bare_python, fmu_dir, tmp_path, names)
    for name in names:
        check_bare_results(name, results)
