"""TcpaLabPlant, DobPiController and ImcController FMUs: validation, equality with the in-process
models, parameter rejection at initialisation, and coexisting instances."""

from __future__ import annotations

import math

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from tcpa_fmi.controllers import dob, imc
from tcpa_fmi.models import lab_plant
from tcpa_fmi.presets import load_preset
from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu

DT = 0.001
NAMES = ["TcpaLabPlant", "DobPiController", "ImcController"]


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_fmu_validates(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name, units", [
    ("TcpaLabPlant", {"v": "V", "load": "N", "wind": "m/s", "y": "%", "y_true": "%", "T": "degC", "Cv": "J/K"}),
    ("DobPiController", {"r": "%", "y": "%", "v": "V", "u": "V2", "u_c": "V2", "d_hat": "V2", "b": "%/(V2.s)"}),
    ("ImcController", {"r": "%", "y": "%", "v": "V", "e_M": "%", "y_desired": "%", "lambda": "s", "b0": "%/(V2.s3)"}),
], ids=NAMES)
def test_fmu_variables_have_units(fmu_dir, name, units):
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    found = {v.name: v.unit for v in md.modelVariables}
    assert {k: found[k] for k in units} == units


def lab_inputs(k):
    """Voltage, load and wind sequences exercising heating, a load step and a wind step."""
    t = k * DT
    return {"v": 6.0 if t < 1.5 else 2.0, "load": 0.02 if 0.5 <= t < 1.0 else 0.0, "wind": 1.5 if t >= 1.0 else 0.0}


def test_lab_plant_fmu_equals_the_model(fmu_dir):
    params = lab_plant.params_from_preset("lab_ch3_2")
    rng = lab_plant.make_rng(params)
    state = lab_plant.initial_state(params, rng)
    fmu = FmuStepper(fmu_dir / "TcpaLabPlant.fmu")
    try:
        worst = 0.0
        for k in range(2000):
            inputs = lab_inputs(k)
            fmu.set(inputs)
            expected = lab_plant.lab_output(params, state)
            worst = max(worst, *(abs(a - b) for a, b in zip(fmu.get("y", "y_true", "T"), expected)))
            fmu.step(DT)
            state = lab_plant.lab_update(params, state, inputs["v"], inputs["load"], inputs["wind"], DT, rng)
        assert worst < 1e-9
        assert state.y > 0.1  # the run did heat the actuator
    finally:
        fmu.close()


def controller_inputs(k):
    """A reference step and a noisy-looking measured signal (open loop: the controller just maps)."""
    t = k * DT
    return {"r": 1.0 if t >= 0.2 else 0.0, "y": 0.8 * (1.0 - math.exp(-t)) + 0.01 * math.sin(37.0 * t)}


@pytest.mark.parametrize("name", ["DobPiController", "ImcController"])
def test_controller_fmu_equals_the_model(fmu_dir, name):
    if name == "DobPiController":
        params = dob.DobParams(**load_preset("ch3_3", "dob"))
        filters = dob.discretize(params, DT)
        state = dob.initial_state(filters)
        output, update = dob.dob_output, dob.dob_update
        names = ("u_fb", "d_hat", "u_c", "u", "v")
        fmu_names = ("u_c", "u", "v", "d_hat")
    else:
        values = load_preset("ch3_4", "imc")
        values["lam"] = values.pop("lambda")
        params = imc.ImcParams(**values)
        filters = imc.discretize(params, DT)
        state = imc.initial_state(filters)
        output = imc.imc_output
        update = lambda p, f, s, o, r, y, dt: imc.imc_update(p, f, s, o, r)  # noqa: E731
        names = ("e_M", "u_c", "u", "v", "y_desired")
        fmu_names = ("u_c", "u", "v", "e_M", "y_desired")
    fmu = FmuStepper(fmu_dir / f"{name}.fmu")
    try:
        worst, moved = 0.0, 0.0
        for k in range(3000):
            inputs = controller_inputs(k)
            fmu.set(inputs)
            out = output(params, filters, state, inputs["r"], inputs["y"])
            expected = dict(zip(names, out))
            got = dict(zip(fmu_names, fmu.get(*fmu_names)))
            worst = max(worst, *(abs(got[n] - expected[n]) for n in fmu_names))
            moved = max(moved, abs(expected["u_c"]))
            fmu.step(DT)
            state = update(params, filters, state, out, inputs["r"], inputs["y"], DT)
        assert worst < 1e-9
        assert moved > 1.0
    finally:
        fmu.close()


BAD = [
    ("TcpaLabPlant", "Cv", 0.0),
    ("TcpaLabPlant", "R0", -73.5),
    ("TcpaLabPlant", "k", 0.0),
    ("DobPiController", "Tc", 0.0),
    ("DobPiController", "b", -0.09),
    ("ImcController", "lambda", 0.0),
    ("ImcController", "a0", -44.09),
]


@pytest.mark.parametrize("name, variable, value", BAD, ids=[f"{n}-{v}" for n, v, _ in BAD])
def test_invalid_parameter_fails_initialisation_with_a_message(fmu_dir, name, variable, value):
    fmu = LoggedFmu(fmu_dir / f"{name}.fmu")
    fmu.set(variable, value)
    fmu.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.fmu.exitInitializationMode()
    assert any("invalid parameter" in m and variable in m for m in fmu.messages), fmu.messages


def test_unstable_imc_model_message_names_the_coefficients(fmu_dir):
    fmu = LoggedFmu(fmu_dir / "ImcController.fmu")
    fmu.set("a1", -1003.0)
    fmu.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.fmu.exitInitializationMode()
    assert any("a2 a1 = " in m and "the model is unstable (Routh-Hurwitz: a2 a1 > a0)" in m
               for m in fmu.messages), fmu.messages


def test_two_lab_plant_instances_coexist(fmu_dir):
    path = fmu_dir / "TcpaLabPlant.fmu"
    first = FmuStepper(path, instance_name="first")
    second = FmuStepper(path, {"seed": 7}, instance_name="second")
    try:
        p1 = lab_plant.params_from_preset("lab_ch3_2")
        p2 = lab_plant.LabPlantParams(**{**p1.__dict__, "seed": 7})
        r1, r2 = lab_plant.make_rng(p1), lab_plant.make_rng(p2)
        s1, s2 = lab_plant.initial_state(p1, r1), lab_plant.initial_state(p2, r2)
        worst = 0.0
        for k in range(500):
            first.set({"v": 5.0})
            second.set({"v": 2.0, "wind": 1.5})
            worst = max(worst, abs(first.get("y")[0] - lab_plant.lab_output(p1, s1).y),
                        abs(second.get("y")[0] - lab_plant.lab_output(p2, s2).y))
            first.step(DT)
            second.step(DT)
            s1 = lab_plant.lab_update(p1, s1, 5.0, 0.0, 0.0, DT, r1)
            s2 = lab_plant.lab_update(p2, s2, 2.0, 0.0, 1.5, DT, r2)
        assert worst < 1e-9
        assert first.get("T")[0] > second.get("T")[0] + 1.0
    finally:
        first.close()
        second.close()


def test_two_controller_instances_coexist(fmu_dir):
    a = FmuStepper(fmu_dir / "ImcController.fmu", {"lambda": 0.25}, instance_name="fast")
    b = FmuStepper(fmu_dir / "ImcController.fmu", {"lambda": 1.0}, instance_name="slow")
    c = FmuStepper(fmu_dir / "DobPiController.fmu", instance_name="dob")
    try:
        for fmu in (a, b, c):
            fmu.set({"r": 1.0, "y": 0.0})
        for _ in range(200):
            for fmu in (a, b, c):
                fmu.step(DT)
        fast, slow = a.get("y_desired")[0], b.get("y_desired")[0]
        assert fast > 10 * slow > 0.0
        assert c.get("u")[0] > 0.0
    finally:
        for fmu in (a, b, c):
            fmu.close()


def test_lab_plant_noise_repeats_across_fmu_instances(fmu_dir):
    runs = []
    for instance in ("one", "two"):
        fmu = FmuStepper(fmu_dir / "TcpaLabPlant.fmu", instance_name=instance)
        try:
            samples = []
            for _ in range(100):
                samples.append(fmu.get("y")[0])
                fmu.step(DT)
            runs.append(samples)
        finally:
            fmu.close()
    assert runs[0] == runs[1]
    assert max(abs(x) for x in runs[0]) > 0.001  # it is noise, not zeros
