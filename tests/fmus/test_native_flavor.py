"""The native flavor of every FMU against the pythonfmu flavor, its reference case and FMPy's validation."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from tcpa_fmi.fmu.build import fmu_sources, load_slave_class
from tests.conftest import REPO
from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu

NATIVE = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]


def _reference(name):
    folder = REPO / "fmus" / name
    ref = read_csv(folder / f"{name}_ref.csv")
    inputs = folder / f"{name}_in.csv"
    return ref, (read_csv(inputs) if inputs.is_file() else None)


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_native_fmu_passes_fmpy_validation(native_fmu_dir, name):
    assert validate_fmu(str(native_fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_native_fmu_reproduces_its_reference_case(native_fmu_dir, name):
    ref, inputs = _reference(name)
    every = round(float(ref["time"][1] - ref["time"][0]) / 0.001)
    res = simulate_fmu(str(native_fmu_dir / f"{name}.fmu"), stop_time=float(ref["time"][-1]), step_size=0.001,
                       output_interval=0.001, input=inputs, output=list(ref.dtype.names[1:]))[::every]
    assert len(res) == len(ref)
    for column in ref.dtype.names[1:]:
        span = max(float(np.ptp(ref[column])), 1e-12)
        assert np.max(np.abs(res[column] - ref[column])) <= 1e-6 * span, column


def _random_case(name, seed):
    """Random valid tunable parameters (start +/- 10 %) and piecewise-constant inputs within the reference range."""
    rng = random.Random(seed)
    slave = load_slave_class(REPO / "fmus" / name)
    _, inputs = _reference(name)
    params = {}
    for var in slave.variables:
        if var.causality == "parameter" and var.type == "Real" and var.name != "Ts":
            start = slave_start(slave, var.name)
            if start != 0.0:
                params[var.name] = start * rng.uniform(0.9, 1.1)
    if {"p1_re", "p1_im", "p2_re", "p2_im"} <= params.keys():  # Pid2Dof: p2 stays the conjugate of p1
        params["p2_re"], params["p2_im"] = params["p1_re"], -params["p1_im"]
    ranges = {}
    for var in slave.variables:
        if var.causality == "input":
            column = inputs[var.name] if inputs is not None and var.name in inputs.dtype.names else np.zeros(1)
            lo, hi = float(np.min(column)), float(np.max(column))
            ranges[var.name] = (lo, hi if hi > lo else lo + 1.0)
    return params, ranges, rng


def slave_start(slave, name):
    from tcpa_fmi.fmu.build import resolve_parameters

    return resolve_parameters(slave)[name]


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
@pytest.mark.parametrize("seed", [1, 2], ids=["seed1", "seed2"])
def test_native_and_python_flavors_agree_to_1e9_on_random_cases(native_fmu_dir, fmu_dir, name, seed):
    params, ranges, rng = _random_case(name, seed)
    steps, hold = 3000, 250
    schedule = [{k: rng.uniform(lo, hi) for k, (lo, hi) in ranges.items()} for _ in range(steps // hold)]
    fmus = [FmuStepper(native_fmu_dir / f"{name}.fmu", params, "native"),
            FmuStepper(fmu_dir / f"{name}.fmu", params, "python")]
    outputs = [v.name for v in load_slave_class(REPO / "fmus" / name).variables
               if v.causality == "output" and v.type == "Real"]
    worst = 0.0
    try:
        for k in range(steps):
            for fmu in fmus:
                fmu.set(schedule[k // hold])
            a, b = (fmu.get(*outputs) for fmu in fmus)
            for x, y in zip(a, b):
                assert math.isfinite(x)
                worst = max(worst, abs(x - y) / max(1.0, abs(y)))
            for fmu in fmus:
                fmu.step()
    finally:
        for fmu in fmus:
            fmu.close()
    assert worst <= 1e-9


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_native_fmu_rejects_a_non_finite_input_with_a_message(native_fmu_dir, name):
    slave = load_slave_class(REPO / "fmus" / name)
    inputs = [v for v in slave.variables if v.causality == "input"]
    if not inputs:
        pytest.skip("no inputs")
    fmu = LoggedFmu(native_fmu_dir / f"{name}.fmu")
    fmu.fmu.enterInitializationMode()
    fmu.fmu.exitInitializationMode()
    with pytest.raises(FMICallException) as error:
        fmu.set(inputs[0].name, math.nan)
    assert error.value.status == fmi2Error
    assert any(f"input {inputs[0].name} = nan is not finite" in m for m in fmu.messages)
    fmu.fmu.freeInstance()


@pytest.mark.parametrize("name, parameter, value", [
    ("TcpaLabPlant", "alpha_R", 0.01),     # the message holds a '%': printed verbatim by both flavors
    ("TcpaPlant", "a0", math.nan),
    ("PiController", "Ki", 1e12),
    ("Pid2Dof", "p1_re", math.inf),
], ids=["percent-sign", "nan", "anti-windup", "pole"])
def test_both_flavors_log_the_same_message_for_an_invalid_parameter(native_fmu_dir, fmu_dir, name, parameter, value):
    messages = []
    for folder in (native_fmu_dir, fmu_dir):
        fmu = LoggedFmu(folder / f"{name}.fmu")  # FMPy's logger proxy is per process: one instance at a time
        fmu.set(parameter, value)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            fmu.fmu.exitInitializationMode()
        messages.append([m for m in fmu.messages if "invalid parameter" in m])
        fmu.fmu.freeInstance()
    assert messages[0] and messages[0] == messages[1]
    assert all(parameter in m for m in messages[0])


@pytest.mark.parametrize("preset, v", [("ch3_2", 2.0), ("ch3_3_standing", 3.0), ("ch3_4", 2.5)])
def test_tcpa_plant_in_model_exchange_follows_the_continuous_step_response(native_fmu_dir, preset, v):
    """fmpy's CVode on the ME interface against scipy.signal's step response of G(s) v^2."""
    from scipy import signal

    from tcpa_fmi.presets import load_preset

    p = load_preset(preset, "plant")
    order = int(p["order"])
    num = np.trim_zeros([p[f"b{i}"] for i in range(order)][::-1], "f")
    den = [1.0] + [p[f"a{i}"] for i in range(order)][::-1]
    start = {k: p[k] for k in ("order", "a0", "a1", "a2", "b0", "b1", "b2") if k in p}
    t_step, stop = 0.5, 20.0
    inputs = np.array([(0.0, 0.0), (t_step, 0.0), (t_step, v), (stop, v)], dtype=[("time", float), ("v", float)])
    res = simulate_fmu(str(native_fmu_dir / "TcpaPlant.fmu"), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-8, stop_time=stop, output_interval=0.01, input=inputs,
                       start_values=start, output=["y"])
    after = res["time"] >= t_step
    grid = np.linspace(0.0, stop - t_step, 195_001)  # 0.1 ms; the ME output grid has extra points at events
    _, response = signal.step((num, den), T=grid)
    expected = np.interp(res["time"][after] - t_step, grid, response) * v * v
    span = float(np.ptp(expected))
    assert span > 0.1
    assert np.max(np.abs(res["y"][after] - expected)) <= 1e-4 * span
    assert np.all(res["y"][res["time"] < t_step] == 0.0)
