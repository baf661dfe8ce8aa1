"""Native TcpaLabPlant, TcpaForce and AntagonisticMechanics: model exchange against the continuous
equations (SciPy), the sensor noise sampled at Ts time events, and parameter rejection with the
messages of the Python models' problems()."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.signal
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from scipy.integrate import solve_ivp

from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
from tcpa_fmi.fmu.variables import sample_period_problems
from tcpa_fmi.models import antagonistic, lab_plant
from tests.conftest import REPO
from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu
from tests.fmus.messages import assert_same_messages

TS = 0.001


def _me(native_fmu_dir, name, stop_time, output_interval, inputs, start_values=None):
    return simulate_fmu(str(native_fmu_dir / f"{name}.fmu"), fmi_type="ModelExchange", solver="CVode",
                        relative_tolerance=1e-8, stop_time=stop_time, output_interval=output_interval,
                        input=inputs, start_values=start_values or {}, record_events=False)


def _steps(name_values: dict[str, list[tuple[float, float]]], stop: float) -> np.ndarray:
    """FMPy input array of piecewise-constant signals given as [(time, value), ...] (same breakpoints)."""
    names = list(name_values)
    times = [t for t, _ in name_values[names[0]]]
    rows = []
    for i, t in enumerate(times):
        end = times[i + 1] if i + 1 < len(times) else stop
        values = [name_values[n][i][1] for n in names]
        rows += [(t, *values), (end, *values)]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def _deviation(simulated: np.ndarray, reference: np.ndarray) -> float:
    """Largest deviation relative to the reference signal's range."""
    return float(np.max(np.abs(simulated - reference)) / np.ptp(reference))


# -- (a) model exchange against the continuous response -------------------------------------------

def test_force_me_step_matches_the_continuous_response_of_g_vf(native_fmu_dir):
    params = antagonistic.ForceParams()
    res = _me(native_fmu_dir, "TcpaForce", 3.0, 0.01, _steps({"v": [(0.0, 5.0)]}, 3.0))
    _, step = scipy.signal.step((params.numerator, params.denominator), T=res["time"])
    assert res["f"][0] == pytest.approx(5.0 * params.numerator[0], rel=1e-12)  # feedthrough at t = 0
    assert _deviation(res["f"], 5.0 * step) <= 1e-4


@pytest.mark.parametrize("elements", [2, 1], ids=["pair", "single"])
def test_mechanics_me_step_matches_the_continuous_response_of_g_fy(native_fmu_dir, elements):
    params = antagonistic.MechanicsParams(elements=elements)
    forces = {"f1": [(0.0, 0.0), (0.1, 0.1)], "f2": [(0.0, 0.0), (0.1, 0.03)], "f_load": [(0.0, 0.0), (0.1, -0.02)]}
    res = _me(native_fmu_dir, "AntagonisticMechanics", 1.0, 0.01, _steps(forces, 1.0), {"elements": elements})
    net = antagonistic.net_force(0.1, 0.03, -0.02, elements)
    t = res["time"]
    force = np.where(t >= 0.1 - 1e-9, net, 0.0)  # held from each sample on (interp=False): exact for the step
    _, y, _ = scipy.signal.lsim((params.numerator, params.denominator), force, t, interp=False)
    assert _deviation(res["y_true"], y) <= 1e-4
    assert np.array_equal(res["y"], res["y_true"])  # noise_sigma = 0 in ch4_2


def _lab_reference(params: lab_plant.LabPlantParams, voltages, stop: float, times: np.ndarray) -> np.ndarray:
    """(dT, y, y') at ``times`` from solve_ivp of the lab plant's equations, with coil contact as a mode."""
    def accel(T, y, w):
        return (1000.0 * params.c * T - params.d * w - params.k * y) / params.m

    pieces, x, contact = [], np.zeros(3), False
    ends = [t for t, _ in voltages[1:]] + [stop]
    for (t, v), end in zip(voltages, ends):
        u = v * v

        def rhs(_, s):
            T, y, w = s
            loss = lab_plant.heat_transfer(params, T, 0.0) * params.Sc * T
            dT = (u / lab_plant.resistance(params, T) - loss) / params.Cv
            return [dT, 0.0, 0.0] if contact else [dT, w, accel(T, y, w)]

        def switch(_, s):
            return accel(s[0], params.y_max, 0.0) if contact else params.y_max - s[1]
        switch.terminal, switch.direction = True, -1

        while t < end:
            sol = solve_ivp(rhs, (t, end), x, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True,
                            events=switch)
            pieces.append((t, sol.t[-1], sol.sol))
            x, t = sol.y[:, -1].copy(), sol.t[-1]
            if sol.status == 1 and contact:
                contact = False
            elif sol.status == 1:
                x[1], x[2] = params.y_max, min(x[2], 0.0)
                contact = accel(x[0], params.y_max, 0.0) > 0.0
    return np.array([next(p(tt) for a, b, p in pieces if a <= tt <= b) for tt in times])


LAB_CASES = {
    "below-contact": ({}, [(0.0, 0.0), (0.5, 4.0), (3.0, 2.0)]),
    "reaches-contact": ({"y_max": 3.0}, [(0.0, 0.0), (0.2, 7.0), (3.0, 0.0)]),
}


@pytest.mark.parametrize("case", list(LAB_CASES), ids=list(LAB_CASES))
def test_lab_plant_me_matches_solve_ivp_of_the_equations(native_fmu_dir, case):
    start, voltages = LAB_CASES[case]
    params = dataclasses.replace(lab_plant.params_from_preset("lab_ch3_2"), **start)
    stop = 5.0
    res = _me(native_fmu_dir, "TcpaLabPlant", stop, 0.01, _steps({"v": voltages}, stop), start)
    ref = _lab_reference(params, voltages, stop, res["time"])
    assert _deviation(res["T"] - params.T_amb, ref[:, 0]) <= 1e-4
    assert _deviation(res["y_true"], ref[:, 1]) <= 1e-4
    assert np.max(res["y_true"]) <= params.y_max
    if case == "reaches-contact":  # solid for a while, then released when it cools
        solid = np.flatnonzero(res["y_true"] == params.y_max)
        assert len(solid) > 50 and res["y_true"][-1] < params.y_max - 0.5
    else:
        assert np.max(ref[:, 1]) < params.y_max - 1.0


# -- (a) the sampled sensor noise in model exchange ------------------------------------------------

NOISY = [("TcpaLabPlant", {"sigma": 0.003, "seed": 3}, {"v": 4.0}),
         ("AntagonisticMechanics", {"noise_sigma": 0.002, "seed": 5}, {"f1": 0.1})]


@pytest.mark.parametrize("name, start, inputs", NOISY, ids=[n for n, _, _ in NOISY])
def test_me_noise_changes_only_at_ts_events_and_equals_the_cs_noise(native_fmu_dir, name, start, inputs):
    stop, samples = 0.05, 50
    res = _me(native_fmu_dir, name, stop, TS / 4, _steps({k: [(0.0, v)] for k, v in inputs.items()}, stop), start)
    cs = FmuStepper(native_fmu_dir / f"{name}.fmu", start)
    try:
        cs.set(inputs)
        cs_noise = []
        for _ in range(samples + 1):
            y, y_true = cs.get("y", "y_true")
            cs_noise.append(y - y_true)
            cs.step(TS)
    finally:
        cs.close()
    me_noise = res["y"] - res["y_true"]
    k = np.floor(res["time"] / TS + 1e-6).astype(int)  # index of the sample held at each time
    assert np.max(np.abs(me_noise - np.array(cs_noise)[k])) <= 1e-12
    assert len(set(np.round(me_noise, 15))) > samples * 0.9  # it is noise, one value per sample


# -- (b) invalid parameters: the Python models' messages ----------------------------------------

MODELS = {"TcpaLabPlant": lab_plant.LabPlantParams, "TcpaForce": antagonistic.ForceParams,
          "AntagonisticMechanics": antagonistic.MechanicsParams}

REJECTED = {
    "TcpaLabPlant": {"Cv": 0.0, "R0": -73.5, "alpha_R": 0.01, "Sc": 0.0, "h0": -1.0, "h_nat": -1.0, "h_wind": -1.0,
                     "m": 0.0, "d": -1.0, "k": 0.0, "c": -1e-3, "y_max": 0.0, "sigma": -0.001, "seed": -1,
                     "T_amb": math.inf, "Ts": 0.0},
    "TcpaForce": {"b0_vy": 0.0, "a1_vy": 0.0, "a0_vy": -7.7, "b0_fy": 0.0, "a1_fy": -1.0, "a0_fy": 0.0},
    "AntagonisticMechanics": {"b0_fy": 0.0, "a1_fy": -13.1, "a0_fy": 0.0, "elements": 3, "noise_sigma": -0.01,
                              "Ts": -0.001},
}


def _python_problems(name: str, values: dict) -> list[str]:
    """The problems the pythonfmu flavor logs: the sample period's, then the model's problems()."""
    cls = MODELS[name]
    slave = load_slave_class(REPO / "fmus" / name)
    table = {var.name: var.start for var in slave.variables if var.causality == "parameter"}
    merged = {**table, **resolve_parameters(slave), **values}
    fields = {f.name for f in dataclasses.fields(cls)}
    problems = sample_period_problems(merged["Ts"]) if "Ts" in table else []
    return problems + cls(**{k: v for k, v in merged.items() if k in fields}).problems()


def _invalid_cases():
    cases = []
    for name, rejected in REJECTED.items():
        slave = load_slave_class(REPO / "fmus" / name)
        for var in slave.variables:
            if var.causality == "parameter" and var.type == "Real":
                cases.append((name, {var.name: math.nan}))
        cases += [(name, {k: v}) for k, v in rejected.items()]
    cases.append(("TcpaLabPlant", {"h0": 0.0, "h_nat": 0.0}))
    # rates needing more than MAX_SUBSTEPS RK4 sub-steps per 1 ms step
    cases += [("TcpaLabPlant", {name: 1e12}) for name in ("d", "k", "Sc", "h0", "h_nat", "h_wind")]
    cases.append(("TcpaLabPlant", {"m": 1e-9, "h_wind": 1e9}))
    cases.append(("TcpaForce", {"b0_vy": 0.0, "b0_fy": 0.0, "a1_vy": -1.0}))
    return cases


INVALID = _invalid_cases()


@pytest.mark.parametrize("name, values", INVALID,
                         ids=[f"{n}-" + "-".join(f"{k}={v!r}" for k, v in values.items()) for n, values in INVALID])
def test_invalid_parameter_fails_initialisation_with_the_python_message(native_fmu_dir, name, values):
    expected = _python_problems(name, values)
    assert expected
    fmu = LoggedFmu(native_fmu_dir / f"{name}.fmu")
    try:
        for key, value in values.items():
            fmu.set(key, value)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as error:
            fmu.fmu.exitInitializationMode()
        assert error.value.status == fmi2Error
        logged = [m for m in fmu.messages if "invalid parameter: " in m]
        assert_same_messages(logged, [f"bad: invalid parameter: {p}" for p in expected])
    finally:
        fmu.fmu.freeInstance()


TUNED = [("TcpaLabPlant", "Cv", -1.0, {"v": 5.0}, "y_true"),
         ("TcpaForce", "a1_vy", 0.0, {"v": 3.0}, "f"),
         ("AntagonisticMechanics", "noise_sigma", -0.5, {"f1": 0.1}, "y")]


@pytest.mark.parametrize("name, parameter, value, inputs, output", TUNED, ids=[t[0] for t in TUNED])
def test_invalid_tunable_parameter_is_an_error_and_a_saved_state_recovers(native_fmu_dir, name, parameter, value,
                                                                          inputs, output):
    path = native_fmu_dir / f"{name}.fmu"
    start = {"noise_sigma": 0.002} if name == "AntagonisticMechanics" else {}
    refused, plain = LoggedFmu(path), FmuStepper(path, start, "plain")
    try:
        for key, v in start.items():
            refused.set(key, v)
        refused.fmu.enterInitializationMode()
        refused.fmu.exitInitializationMode()
        vr = {n: refused.vars[n].valueReference for n in (parameter, output, *inputs)}
        old = refused.fmu.getReal([vr[parameter]])[0]
        trace = []
        for k in range(300):
            for key, v in inputs.items():
                refused.set(key, v)
            plain.set(inputs)
            if k == 100:
                saved = refused.fmu.getFMUstate()
                with pytest.raises(FMICallException) as error:
                    refused.set(parameter, value)
                assert error.value.status == fmi2Error
                assert refused.fmu.getReal([vr[parameter]])[0] == old
                with pytest.raises(FMICallException):  # the error state
                    refused.fmu.doStep(currentCommunicationPoint=k * TS, communicationStepSize=TS)
                assert "bad: fmi2DoStep: instance is in the error state after: bad: invalid parameter: " \
                    in refused.messages[-1]
                refused.fmu.setFMUstate(saved)
                refused.fmu.freeFMUstate(saved)
            trace.append((refused.fmu.getReal([vr[output]])[0], plain.get(output)[0]))
            refused.fmu.doStep(currentCommunicationPoint=k * TS, communicationStepSize=TS)
            plain.step(TS)
        expected = _python_problems(name, {parameter: value})
        assert_same_messages([m for m in refused.messages if m.startswith("bad: invalid parameter")],
                             [f"bad: invalid parameter: {p}" for p in expected])
        assert all(a == b for a, b in trace) and trace[-1][0] != trace[0][0]
    finally:
        refused.fmu.terminate()
        refused.fmu.freeInstance()
        plain.close()
