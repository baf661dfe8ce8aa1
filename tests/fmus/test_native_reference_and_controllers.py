"""Native Reference, PiController, DobPiController and ImcController: model exchange (switching
instants and samples as time events), parameter rejection with the Python models' messages (numbers
compared as numbers), the Routh-Hurwitz check of the IMC model, and an invalid tunable parameter after
initialisation (the error state, left by restoring a saved FMU state)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2Error

from tcpa_fmi import signals
from tcpa_fmi.controllers import dob, imc, pi
from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
from tcpa_fmi.fmu.variables import sample_period_problems
from tests.conftest import REPO
from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu
from tests.fmus.messages import assert_same_messages, same_message


def starts(name):
    """Parameter start values of a build: the slave's preset, and Ts = 1 ms for the controllers."""
    values = resolve_parameters(load_slave_class(REPO / "fmus" / name))
    return values if name == "Reference" else {"Ts": 0.001, **values}


def python_problems(name, values):
    """The messages the Python flavor logs for these parameter values (its models' problems())."""
    if name == "Reference":
        fields = {k: v for k, v in values.items() if k in signals.ReferenceParams.__dataclass_fields__}
        return signals.ReferenceParams(**fields).problems()
    if name == "PiController":
        found = pi.PiParams(Kp=values["Kp"], Ki=values["Ki"], u_min=values["u_min"], u_max=values["u_max"],
                            anti_windup=values["anti_windup"],
                            sqrt_compensation=values["sqrt_compensation"]).problems(values["Ts"])
    elif name == "DobPiController":
        found = dob.DobParams(**{k: values[k] for k in ("a", "b", "Tc", "Kp", "Ki", "u_min", "u_max",
                                                         "anti_windup", "observer")}).problems(values["Ts"])
    else:
        found = imc.ImcParams(lam=values["lambda"], **{k: values[k] for k in ("a0", "a1", "a2", "b0", "u_min",
                                                                              "u_max", "feedforward")}).problems()
        found = with_routh_hurwitz(found, values)
    return sample_period_problems(values["Ts"]) + found


def routh_hurwitz(a0, a1, a2):
    """The IMC model's stability problems, written here from the Routh-Hurwitz conditions of
    s^3 + a2 s^2 + a1 s + a0: a0 > 0, a2 > 0, a2 a1 > a0, one message per violated inequality;
    a2 = 0 is the model of order 2 (a1 > 0, a0 > 0), a2 = a1 = 0 of order 1 (a0 > 0)."""
    found = []
    if a2 == 0.0:
        lower = [] if a1 == 0.0 or a1 > 0 else [f"a1 = {a1!r}: the model is unstable (Routh-Hurwitz: a1 > 0)"]
        return lower + ([] if a0 > 0 else [f"a0 = {a0!r}: the model is unstable (Routh-Hurwitz: a0 > 0)"])
    if not a0 > 0:
        found.append(f"a0 = {a0!r}: the model is unstable (Routh-Hurwitz: a0 > 0)")
    if not a2 > 0:
        found.append(f"a2 = {a2!r}: the model is unstable (Routh-Hurwitz: a2 > 0)")
    if not a2 * a1 > a0:
        found.append(f"a2 a1 = {a2 * a1!r} <= a0 = {a0!r}: the model is unstable (Routh-Hurwitz: a2 a1 > a0)")
    return found


def with_routh_hurwitz(found, values):
    """The Python flavor's problems with its stability problems (numpy.roots poles before issue 17,
    Routh-Hurwitz after) replaced by routh_hurwitz's, at the place of the first."""
    stability = [i for i, p in enumerate(found) if "pole at s" in p or "Routh-Hurwitz" in p]
    if not stability:
        return found
    rest = [p for i, p in enumerate(found) if i not in stability]
    at = stability[0]
    return rest[:at] + routh_hurwitz(values["a0"], values["a1"], values["a2"]) + rest[at:]


def set_value(fmu, name, value):
    """Set one variable of a LoggedFmu, Strings included."""
    if isinstance(value, str):
        fmu.fmu.setString([fmu.vars[name].valueReference], [value])
    else:
        fmu.set(name, value)


def logged_problems(fmu):
    return [m for m in fmu.messages if m.startswith("bad: invalid parameter: ")]


# -- Reference in model exchange: r jumps at time events only, at its switching instants ----------------

REFERENCE_CASES = {
    "step": dict(kind="step", offset=0.5, amplitude=2.0, start_time=0.3737),
    "pulse": dict(kind="pulse", offset=-0.5, amplitude=1.5, start_time=0.2537, period=0.41, duty=0.3),
    "multistep": dict(kind="multistep", levels="2 4, 6 4 2", hold=0.3071, start_time=0.1033),
    "sine": dict(kind="sine", offset=2.0, amplitude=1.0, frequency=2.0, phase=0.3, start_time=0.2013),
    "composite": dict(kind="composite", offset=1.0, amplitude=1.0, frequency=1.0, amplitude2=0.5, frequency2=3.0,
                      start_time=0.1517),
}
STOP = 2.0


def switching_instants(p):
    """Where r(t) of these parameters is discontinuous, up to STOP."""
    t0 = p["start_time"]
    if p["kind"] == "pulse":
        edges = [t0 + k * p["period"] + d for k in range(10) for d in (0.0, p["duty"] * p["period"])]
    elif p["kind"] == "multistep":
        edges = [t0 + k * p["hold"] for k in range(len(signals.parse_levels(p["levels"])))]
    else:
        edges = [t0]
    return sorted(t for t in edges if t < STOP)


@pytest.mark.parametrize("kind", list(REFERENCE_CASES), ids=list(REFERENCE_CASES))
def test_reference_me_jumps_only_at_its_switching_instants_and_equals_the_signal(native_fmu_dir, kind):
    changes = REFERENCE_CASES[kind]
    params = signals.ReferenceParams(**{**starts("Reference"), **changes})
    res = simulate_fmu(str(native_fmu_dir / "Reference.fmu"), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-8, stop_time=STOP, output_interval=0.01, start_values=changes,
                       output=["r"])
    t, r = res["time"], res["r"]
    events, expected = t[1:][np.diff(t) == 0.0], switching_instants(changes)
    assert len(events) == len(expected) and np.allclose(events, expected, rtol=0, atol=1e-12)
    span = float(np.ptp(r))
    for i in range(len(t)):
        if i + 1 < len(t) and t[i + 1] == t[i]:  # before an event: the left limit, r is still the old value
            assert abs(r[i] - signals.reference_value(params, t[i] - 1e-9)) <= 1e-7 * span
        else:  # between events and after one: r(t) itself
            assert abs(r[i] - signals.reference_value(params, t[i])) <= 1e-12 * max(1.0, abs(r[i]))


@pytest.mark.parametrize("kind", list(REFERENCE_CASES), ids=list(REFERENCE_CASES))
def test_reference_cs_equals_the_signal_at_points_rounded_to_1ns_from_the_start_time(native_fmu_dir, kind):
    """As the Python slave: r at the start time of fmi2SetupExperiment, then at round(t + h, 9)."""
    changes = REFERENCE_CASES[kind]
    params = signals.ReferenceParams(**{**starts("Reference"), **changes})
    md = read_model_description(str(native_fmu_dir / "Reference.fmu"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(native_fmu_dir / "Reference.fmu")),
                      modelIdentifier="Reference", instanceName="cs")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave.instantiate()
    time = 0.1003
    slave.setupExperiment(startTime=time)
    for name, value in changes.items():
        (slave.setString if isinstance(value, str) else slave.setReal)([vr[name]], [value])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    expected_time, worst, h = time, 0.0, 0.001
    try:
        for _ in range(1900):
            (r,) = slave.getReal([vr["r"]])
            expected = signals.reference_value(params, expected_time)
            worst = max(worst, abs(r - expected) / max(1.0, abs(expected)))
            slave.doStep(currentCommunicationPoint=time, communicationStepSize=h)
            expected_time = round(time + h, 9)
            time += h  # accumulated as a master does; the FMU rounds it to the 1 ns grid
    finally:
        slave.terminate()
        slave.freeInstance()
    assert worst <= 1e-12


def test_reference_me_reschedules_its_events_when_a_timing_parameter_changes(native_fmu_dir):
    path = native_fmu_dir / "Reference.fmu"
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier="Reference",
                      instanceName="me")
    model.instantiate()
    model.setupExperiment(startTime=0.0)
    model.setString([vr["kind"]], ["pulse"])
    model.setReal([vr[n] for n in ("offset", "amplitude", "start_time", "period", "duty")], [1.0, 2.0, 0.1, 1.0, 0.5])
    model.enterInitializationMode()
    model.exitInitializationMode()
    try:
        assert model.newDiscreteStates()[4:] == (True, 0.1)
        assert model.getReal([vr["r"]]) == [1.0]
        for time, expected in ((0.1, (0.6, 3.0)), (0.3, (0.4, 1.0))):
            model.enterContinuousTimeMode()
            model.setTime(time)
            model.enterEventMode()
            if time == 0.3:  # the period shrinks to 0.3 s: at t = 0.3 the pulse is in its low half
                model.setReal([vr["period"]], [0.3])
            next_time = model.newDiscreteStates()[5]
            assert (next_time, *model.getReal([vr["r"]])) == pytest.approx(expected, abs=1e-15)
    finally:
        model.terminate()
        model.freeInstance()


# -- controllers in model exchange: samples at k Ts, outputs held in between, equal to CS -------------

def piecewise_inputs(ts, stop, seed):
    """Random r, y held over random multiples of ts before stop: switch indices k (at k ts) and values."""
    rng = random.Random(seed)
    switches = [0]
    while switches[-1] + 40 < round(stop / ts):
        switches.append(switches[-1] + rng.randint(5, 40))
    values = [(rng.uniform(0.0, 6.0), rng.uniform(0.0, 6.0)) for _ in switches]
    return switches, values


def input_table(ts, stop, switches, values):
    """The held inputs as FMPy input rows: a repeated time at each switch (an input event)."""
    rows, current = [(0.0, *values[0])], values[0]
    for k, value in zip(switches[1:], values[1:]):
        rows += [(k * ts, *current), (k * ts, *value)]
        current = value
    rows.append((stop, *current))
    return np.array(rows, dtype=[("time", float), ("r", float), ("y", float)])


ME_CASES = [("PiController", 0.001, {}), ("PiController", 0.002, {"anti_windup": False}),
            ("DobPiController", 0.001, {}), ("DobPiController", 0.0025, {"anti_windup": True}),
            ("ImcController", 0.001, {}), ("ImcController", 0.002, {"feedforward": True, "lambda": 0.05})]


@pytest.mark.parametrize("name, ts, changes", ME_CASES,
                         ids=[f"{n}-Ts{ts}{'-' + '-'.join(c) if c else ''}" for n, ts, c in ME_CASES])
def test_controller_me_samples_every_ts_holds_its_outputs_and_equals_cs(native_fmu_dir, name, ts, changes):
    stop = 0.3
    switches, values = piecewise_inputs(ts, stop, seed=len(name))
    outputs = [v.name for v in load_slave_class(REPO / "fmus" / name).variables if v.causality == "output"]
    start_values = {"Ts": ts, **changes}
    res = simulate_fmu(str(native_fmu_dir / f"{name}.fmu"), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-8, stop_time=stop, output_interval=ts / 2,
                       input=input_table(ts, stop, switches, values), start_values=start_values, output=outputs)
    # the co-simulation flavor sampled at the same instants with the same inputs
    cs = FmuStepper(native_fmu_dir / f"{name}.fmu", start_values, "cs")
    samples = []
    try:
        for k in range(int(round(stop / ts)) + 1):
            j = max(i for i, s in enumerate(switches) if s <= k)
            cs.set({"r": values[j][0], "y": values[j][1]})
            samples.append(cs.get(*outputs))
            cs.step(ts)
    finally:
        cs.close()
    samples = np.array(samples)
    t = res["time"]
    me = np.array([list(row)[1:] for row in res])
    sample_of = np.floor(t / ts + 1e-6).astype(int)
    at_sample = np.abs(t - np.round(t / ts) * ts) < 1e-9
    post = np.r_[t[1:] != t[:-1], True]  # the last row of a time: after its event
    assert np.array_equal(np.unique(t[~post]), np.unique(t[at_sample & (t > 0)]))
    scale = np.maximum(1.0, np.abs(samples[sample_of[post]]))
    assert np.max(np.abs(me[post] - samples[sample_of[post]]) / scale) <= 1e-12
    before = ~post  # rows just before a sample's event hold the previous sample's outputs
    assert np.max(np.abs(me[before] - samples[sample_of[before] - 1])) <= 1e-12 * np.max(np.abs(samples))
    assert np.ptp(samples, axis=0).max() > 1.0  # the inputs did move the outputs


# -- invalid parameters: fmi2Error at initialisation, the Python flavor's messages ---------------------

nan, inf = math.nan, math.inf
INVALID = {
    "Reference": [
        {"kind": "ramp"}, {"kind": "pulse", "period": 0.0}, {"kind": "pulse", "duty": 1.0},
        {"kind": "pulse", "duty": 0.0, "period": -2.0}, {"kind": "sine", "frequency": -1.0},
        {"kind": "composite", "frequency2": -0.5}, {"kind": "multistep", "hold": 0.0},
        {"kind": "multistep", "levels": "2 x 4"}, {"kind": "multistep", "levels": ""},
        {"kind": "multistep", "levels": "1 nan"}, {"kind": "multistep", "levels": "1e 2"},
        {"kind": "multistep", "levels": " , ,"}, {"kind": "multistep", "levels": "1__0"},
        {"kind": "multistep", "levels": "0x10"}, {"kind": "multistep", "levels": "inf"},
        {"offset": inf}, {"amplitude": -inf}, {"start_time": inf}, {"phase": inf}, {"amplitude2": inf},
        {"kind": "nope", "hold": nan},
    ] + [{name: nan} for name in ("offset", "amplitude", "start_time", "period", "duty", "frequency", "phase",
                                  "amplitude2", "frequency2", "hold")],
    "PiController": [
        {"Kp": nan}, {"Kp": -1.0}, {"Kp": inf}, {"Ki": nan}, {"Ki": -2.0}, {"u_min": nan}, {"u_min": -1.0},
        {"u_max": nan}, {"u_max": -5.0}, {"Kp": 0.0}, {"Ts": nan}, {"Ts": 0.0}, {"Ts": -1.0, "Kp": -1.0},
        {"Ki": -1.0, "u_max": 0.0, "u_min": -1.0}, {"Ki": 1e12}, {"Ki": 160000.0}, {"Ts": 1e12},
        {"Ki": 1e12, "u_max": 0.0},
    ],
    "DobPiController": [
        {"a": nan}, {"a": inf}, {"b": nan}, {"b": 0.0}, {"Tc": nan}, {"Tc": -0.1}, {"Kp": nan}, {"Kp": -1.0},
        {"Ki": nan}, {"Ki": -1.0}, {"u_min": nan}, {"u_min": -1.0}, {"u_max": nan}, {"u_max": 0.0},
        {"anti_windup": True, "Kp": 0.0}, {"Ts": nan}, {"Ts": 0.0}, {"b": nan, "Ki": -1.0},
        {"Tc": 0.0, "b": -1.0, "Ts": -inf}, {"anti_windup": True, "Ki": 1e12},
        {"anti_windup": True, "Ki": 50000.0}, {"anti_windup": True, "Ts": 1e12, "Tc": 0.0},
    ],
    "ImcController": [
        {"lambda": nan}, {"lambda": 0.0}, {"a0": nan}, {"a0": -44.09}, {"a1": nan}, {"a1": -1003.0},
        {"a2": nan}, {"a2": -371.1}, {"b0": nan}, {"b0": 0.0}, {"u_min": nan}, {"u_min": -1.0},
        {"u_max": nan}, {"u_max": 0.0}, {"Ts": nan}, {"Ts": -0.001}, {"a0": -44.09, "u_max": -1.0},
        {"a2": -1.0, "a1": 1.0, "a0": 1.0}, {"a0": 0.0}, {"a0": 0.0, "a1": 0.0, "a2": 0.0},
        {"lambda": -1.0, "b0": 0.0, "u_min": -2.0},
    ],
}
INVALID_CASES = [(name, changes) for name, cases in INVALID.items() for changes in cases]


@pytest.mark.parametrize("name, changes", INVALID_CASES,
                         ids=[f"{n}-" + "-".join(f"{k}={v}" for k, v in c.items()) for n, c in INVALID_CASES])
def test_invalid_parameter_fails_initialisation_with_the_python_message(native_fmu_dir, name, changes):
    expected = python_problems(name, {**starts(name), **changes})
    assert expected  # the case is invalid for the Python flavor too
    fmu = LoggedFmu(native_fmu_dir / f"{name}.fmu")
    try:
        for key, value in changes.items():
            set_value(fmu, key, value)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as error:
            fmu.fmu.exitInitializationMode()
        assert error.value.status == fmi2Error
        assert_same_messages(logged_problems(fmu), [f"bad: invalid parameter: {p}" for p in expected])
    finally:
        fmu.fmu.freeInstance()


def unstable_models(n, seed):
    """Denominators (a0, a1, a2) with poles in the closed right half plane: random coefficients,
    repeated and nearly repeated roots, complex pairs, poles at 0."""
    rng = random.Random(seed)
    models = []
    while len(models) < n:
        shape = rng.choice(["coefficients", "double", "pair", "triple", "integers"])
        if shape == "coefficients":
            a = tuple(rng.choice([1, -1]) * 10 ** rng.uniform(-3, 4) for _ in range(3))
        elif shape == "integers":
            a = tuple(float(rng.randint(-5, 5)) for _ in range(3))
        else:
            x, im = rng.uniform(-2, 3), 10 ** rng.uniform(-9, 1)
            roots = {"double": [x, x, rng.uniform(-2, 3)], "triple": [x, x, x],
                     "pair": [complex(x, im), complex(x, -im), rng.uniform(-2, 3)]}[shape]
            c = np.real(np.poly(roots))
            a = (float(c[3]), float(c[2]), float(c[1]))
        if imc.ImcParams(a0=a[0], a1=a[1], a2=a[2]).problems():
            models.append(a)
    return models


def test_unstable_imc_model_is_refused_by_routh_hurwitz_where_numpy_finds_a_pole_with_re_ge_0(native_fmu_dir):
    """Refused exactly where a pole is in the closed right half plane (numpy.roots, away from the
    boundary), with one message per violated inequality."""
    mismatches = []
    models = unstable_models(100, seed=4) + [(6.0, 11.0, 6.0), (1.0, 3.0, 3.0), (0.5, 2.0, 1.5)]  # stable ones too
    for a0, a1, a2 in models:
        poles = np.roots([1.0, a2, a1, a0])
        unstable = bool(np.any(poles.real >= 0.0))
        expected = routh_hurwitz(a0, a1, a2)
        if abs(a2 * a1 - a0) > 1e-9 * max(1.0, abs(a0)) and min(abs(a0), abs(a2)) > 1e-9:
            assert bool(expected) == unstable, (a0, a1, a2, poles)
        fmu = LoggedFmu(native_fmu_dir / "ImcController.fmu")
        for key, value in (("a0", a0), ("a1", a1), ("a2", a2)):
            fmu.set(key, value)
        fmu.fmu.enterInitializationMode()
        if expected:
            with pytest.raises(FMICallException):
                fmu.fmu.exitInitializationMode()
        else:
            fmu.fmu.exitInitializationMode()
        logged = logged_problems(fmu)
        want = [f"bad: invalid parameter: {p}" for p in expected]
        if len(logged) != len(want) or not all(same_message(a, b) for a, b in zip(logged, want)):
            mismatches.append(((a0, a1, a2), want, logged))
        fmu.fmu.freeInstance()
    assert mismatches == []


LEVELS = ["2 4 6 4 2", "1000 2.5e-1 ,-3 .5 5. -0 1E2", "\t7,8\n9\v10", "1e-400 1e300 -25.01e01"]


@pytest.mark.parametrize("levels", LEVELS, ids=[f"levels{i}" for i in range(len(LEVELS))])
def test_multistep_levels_are_read_as_the_python_signal_reads_them(native_fmu_dir, levels):
    """Decimal numbers separated by spaces or commas; at a switching instant either level (the two
    languages round t - start_time and its quotient by hold their own way)."""
    changes = {"kind": "multistep", "levels": levels, "hold": 0.1, "start_time": 0.05}
    params = signals.ReferenceParams(**{**starts("Reference"), **changes})
    assert not params.problems()
    res = simulate_fmu(str(native_fmu_dir / "Reference.fmu"), stop_time=1.0, step_size=0.001, output_interval=0.01,
                       start_values=changes, output=["r"])
    for t, r in zip(res["time"], res["r"]):
        allowed = {signals.reference_value(params, round(t, 9) + d) for d in (-1e-9, 0.0, 1e-9)}
        assert float(r) in allowed, (t, r, allowed)


# -- a tunable parameter set invalid after initialisation: the error state; a saved state recovers ----

AFTER_INIT = [("Reference", {"kind": "pulse", "period": 0.05}, "period", -1.0),
              ("Reference", {"kind": "multistep", "hold": 0.1}, "hold", 0.0),
              ("PiController", {}, "Kp", -1.0), ("PiController", {}, "u_max", nan),
              ("DobPiController", {}, "Tc", 0.0), ("DobPiController", {"anti_windup": True}, "Kp", 0.0),
              ("ImcController", {}, "a0", -44.09), ("ImcController", {}, "lambda", -0.5)]


@pytest.mark.parametrize("name, start, variable, value", AFTER_INIT,
                         ids=[f"{n}-{v}={x}" for n, _, v, x in AFTER_INIT])
def test_invalid_tunable_parameter_after_initialisation_is_an_error_and_a_saved_state_recovers(
        native_fmu_dir, name, start, variable, value):
    expected = python_problems(name, {**starts(name), **start, variable: value})
    path = native_fmu_dir / f"{name}.fmu"
    outputs = [v.name for v in load_slave_class(REPO / "fmus" / name).variables
               if v.causality == "output" and v.type == "Real"]
    inputs = [v.name for v in load_slave_class(REPO / "fmus" / name).variables if v.causality == "input"]
    tuned = LoggedFmu(path)
    for key, val in start.items():
        set_value(tuned, key, val)
    tuned.fmu.enterInitializationMode()
    tuned.fmu.exitInitializationMode()
    untouched = FmuStepper(path, start, "untouched")
    refs = [tuned.vars[n].valueReference for n in outputs]
    rng = random.Random(3)
    worst, time = 0.0, 0.0
    try:
        for k in range(600):
            if k % 50 == 0:
                values = {n: rng.uniform(0.0, 5.0) for n in inputs}
                for key, val in values.items():
                    tuned.set(key, val)
                untouched.set(values)
            if k == 200:
                saved = tuned.fmu.getFMUstate()
                with pytest.raises(FMICallException) as error:
                    tuned.set(variable, value)
                assert error.value.status == fmi2Error
                assert_same_messages(logged_problems(tuned), [f"bad: invalid parameter: {p}" for p in expected])
                with pytest.raises(FMICallException):
                    tuned.fmu.doStep(currentCommunicationPoint=time, communicationStepSize=0.001)
                assert tuned.messages[-1].startswith("bad: fmi2DoStep: instance is in the error state after: "
                                                     "bad: invalid parameter: ")
                tuned.fmu.setFMUstate(saved)
                tuned.fmu.freeFMUstate(saved)
            a, b = tuned.fmu.getReal(refs), untouched.get(*outputs)
            worst = max(worst, max(abs(x - y) for x, y in zip(a, b)))
            tuned.fmu.doStep(currentCommunicationPoint=time, communicationStepSize=0.001)
            untouched.step(0.001)
            time += 0.001
        assert worst == 0.0
    finally:
        tuned.fmu.terminate()
        tuned.fmu.freeInstance()
        untouched.close()
