"""The native flavor of every FMU against the pythonfmu flavor, its reference case and FMPy's validation."""

from __future__ import annotations

import itertools
import math
import random
import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from tcpa_fmi.fmu.build import fmu_sources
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


FLAVOR_RTOL = 1e-12
"""Native and pythonfmu outputs agree within this fraction of the output's range over the run (issue 17: the
flavors' arithmetic is numerically, not bit-for-bit, the same). Measured on 2026-12-17: 0 (bit-identical)."""

DISCRETE_VALUES = {
    ("AntagonisticMechanics", "elements"): (1, 2),
    ("AntagonisticMechanics", "seed"): (1, 12345),
    ("AntagonisticP", "antagonistic"): (True, False),
    ("ArmPiAw", "anti_windup"): (True, False),
    ("DobPiController", "anti_windup"): (True, False),
    ("DobPiController", "observer"): (True, False),
    ("ImcController", "feedforward"): (True, False),
    ("PiController", "anti_windup"): (True, False),
    ("PiController", "sqrt_compensation"): (True, False),
    ("Pid2Dof", "feedback"): (True, False),
    ("Reference", "kind"): ("step", "pulse", "sine", "composite", "multistep"),
    ("Reference", "levels"): ("2 4 6 4 2", "1.5, -3 0.25"),
    ("TcpaLabPlant", "seed"): (1, 12345),
    ("TcpaPlant", "order"): (1, 2, 3),
}
"""Every value compared across flavors of every Boolean, Integer and String parameter (Integers and Strings: each
meaning, or two seeds)."""

_REFERENCE_FEATURES = {"offset": 0.3, "period": 1.0, "frequency": 1.0, "phase": 0.2, "amplitude2": 0.5,
                       "frequency2": 2.5, "hold": 0.4}  # every kind's features within the 3 s run
DISCRETE_EXTRA = {
    ("AntagonisticMechanics", "seed"): {"noise_sigma": 0.01},  # the seed decides the noise only if there is some
    ("Reference", "kind"): _REFERENCE_FEATURES,
    ("Reference", "levels"): {**_REFERENCE_FEATURES, "kind": "multistep"},  # the levels of a multistep
}
"""Parameters set with the discrete values so that each value shows within a short run
(:func:`test_each_discrete_parameter_value_changes_the_outputs`)."""

DISCRETE_CASES = [pytest.param(name, parameter, value, id=f"{name}-{parameter}={value}")
                  for (name, parameter), values in DISCRETE_VALUES.items() for value in values]


def _start_values(md) -> dict[str, object]:
    """Parameter start values of a model description, typed."""
    typed = {"Real": float, "Integer": int, "Boolean": lambda text: text == "true", "String": str}
    return {v.name: typed[v.type](v.start) for v in md.modelVariables if v.causality == "parameter"}


def _random_case(fmu: Path, name: str, seed: int):
    """Random valid tunable parameters (start +/- 10 %) and a piecewise-constant input schedule within the
    reference case's input range: 3000 steps, inputs held 250 steps."""
    rng = random.Random(seed)
    md = read_model_description(str(fmu))
    start = _start_values(md)
    _, inputs = _reference(name)
    params = {v.name: start[v.name] * rng.uniform(0.9, 1.1) for v in md.modelVariables
              if v.causality == "parameter" and v.type == "Real" and v.name != "Ts" and start[v.name] != 0.0}
    if {"p1_re", "p1_im", "p2_re", "p2_im"} <= params.keys():  # Pid2Dof: p2 stays the conjugate of p1
        params["p2_re"], params["p2_im"] = params["p1_re"], -params["p1_im"]
    ranges = {}
    for var in md.modelVariables:
        if var.causality == "input":
            column = inputs[var.name] if inputs is not None and var.name in inputs.dtype.names else np.zeros(1)
            lo, hi = float(np.min(column)), float(np.max(column))
            ranges[var.name] = (lo, hi if hi > lo else lo + 1.0)
    schedule = [{k: rng.uniform(lo, hi) for k, (lo, hi) in ranges.items()} for _ in range(3000 // 250)]
    return params, schedule


def run_outputs(fmu: Path, params: dict, schedule: list[dict], hold: int = 250) -> np.ndarray:
    """Every Real output (columns, in model-description order) at each of len(schedule) * hold steps of 1 ms,
    the inputs of ``schedule[k]`` held over ``hold`` steps."""
    md = read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    stepper = FmuStepper(fmu, params)
    rows = []
    try:
        for k in range(len(schedule) * hold):
            stepper.set(schedule[k // hold])
            rows.append(stepper.get(*outputs))
            stepper.step()
    finally:
        stepper.close()
    return np.array(rows)


def flavor_deviation(native: Path, python: Path, params: dict, schedule: list[dict]) -> float:
    """Largest |native - python| over the Real outputs, each divided by the pythonfmu output's range over
    the run (by 1 where that range is 0)."""
    a, b = run_outputs(native, params, schedule), run_outputs(python, params, schedule)
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    span = np.ptp(b, axis=0)
    return float(np.max(np.abs(a - b) / np.where(span > 0, span, 1.0)))


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
@pytest.mark.parametrize("seed", [1, 2], ids=["seed1", "seed2"])
def test_native_and_python_flavors_agree_on_random_cases(native_fmu_dir, fmu_dir, name, seed):
    params, schedule = _random_case(fmu_dir / f"{name}.fmu", name, seed)
    assert flavor_deviation(native_fmu_dir / f"{name}.fmu", fmu_dir / f"{name}.fmu", params, schedule) <= FLAVOR_RTOL


def test_every_discrete_parameter_value_is_compared(native_fmu_dir):
    """DISCRETE_VALUES names every Boolean, Integer and String parameter of every native FMU, both Booleans."""
    found = set()
    for name in NATIVE:
        md = read_model_description(str(native_fmu_dir / f"{name}.fmu"))
        found |= {(name, v.name) for v in md.modelVariables if v.causality == "parameter" and v.type != "Real"}
    assert found == set(DISCRETE_VALUES)
    for key, values in DISCRETE_VALUES.items():
        if isinstance(values[0], bool):
            assert set(values) == {True, False}, key


@pytest.mark.parametrize("name, parameter, value", DISCRETE_CASES)
def test_native_and_python_flavors_agree_for_every_discrete_parameter_value(native_fmu_dir, fmu_dir,
                                                                            name, parameter, value):
    params, schedule = _random_case(fmu_dir / f"{name}.fmu", name, seed=1)
    params.update(DISCRETE_EXTRA.get((name, parameter), {}), **{parameter: value})
    assert flavor_deviation(native_fmu_dir / f"{name}.fmu", fmu_dir / f"{name}.fmu", params, schedule) <= FLAVOR_RTOL


@pytest.mark.parametrize("name, parameter", list(DISCRETE_VALUES), ids=[f"{n}-{p}" for n, p in DISCRETE_VALUES])
def test_each_discrete_parameter_value_changes_the_outputs(native_fmu_dir, name, parameter):
    """The cases above compare different behaviours: every pair of values gives different outputs."""
    fmu = native_fmu_dir / f"{name}.fmu"
    params, schedule = _random_case(fmu, name, seed=1)
    params.update(DISCRETE_EXTRA.get((name, parameter), {}))
    values = DISCRETE_VALUES[name, parameter]
    runs = [run_outputs(fmu, {**params, parameter: value}, schedule) for value in values]
    for (i, first), (j, second) in itertools.combinations(enumerate(runs), 2):
        scale = np.maximum(np.ptp(first, axis=0), np.ptp(second, axis=0))
        changed = np.max(np.abs(second - first), axis=0) > 1e-6 * scale
        assert np.any(changed), f"{parameter} = {values[i]!r} and {values[j]!r} give the same outputs"


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_native_fmu_rejects_a_non_finite_input_with_a_message(native_fmu_dir, name):
    md = read_model_description(str(native_fmu_dir / f"{name}.fmu"))
    inputs = [v for v in md.modelVariables if v.causality == "input"]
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


NUMBER = re.compile(r"(?<![\w.])[-+]?(?:inf|nan|\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)(?![\w.])")
"""A number in a message, in any of the formats the flavors print (0.01, 1e+12, 1000000000000.0, nan, -inf)."""


def names_parameter_and_value(message: str, parameter: str, value: float) -> bool:
    """The message names ``parameter`` and holds ``value`` as a number."""
    numbers = [float(token) for token in NUMBER.findall(message)]
    return parameter in message and any(n == value or (math.isnan(n) and math.isnan(value)) for n in numbers)


@pytest.mark.parametrize("name, parameter, value", [
    ("TcpaLabPlant", "alpha_R", 0.01),     # the message holds a '%': printed verbatim by both flavors
    ("TcpaPlant", "a0", math.nan),
    ("PiController", "Ki", 1e12),
    ("Pid2Dof", "p1_re", math.inf),
], ids=["percent-sign", "nan", "anti-windup", "pole"])
def test_both_flavors_refuse_an_invalid_parameter_naming_it_and_its_value(native_fmu_dir, fmu_dir, name,
                                                                         parameter, value):
    messages = []
    for folder in (native_fmu_dir, fmu_dir):
        fmu = LoggedFmu(folder / f"{name}.fmu")  # FMPy's logger proxy is per process: one instance at a time
        fmu.set(parameter, value)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            fmu.fmu.exitInitializationMode()
        messages.append([m for m in fmu.messages if "invalid parameter" in m])
        fmu.fmu.freeInstance()
    native, python = messages
    assert native and python
    for flavor in messages:
        assert any(names_parameter_and_value(m, parameter, value) for m in flavor), flavor
    assert sorted(m.count("%") for m in native) == sorted(m.count("%") for m in python)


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
