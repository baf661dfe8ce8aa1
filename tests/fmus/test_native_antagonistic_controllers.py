"""Native AntagonisticP, Pid2Dof and ArmPiAw: discrete blocks in model exchange, parameter rejection, Pid2Dof twin.

(a) In model exchange each controller samples its inputs at time events t0 + k Ts, holds its outputs
    in between and updates its state with h = Ts: with step inputs, the outputs change only at
    multiples of Ts, and there they equal the co-simulation outputs (same inputs, step Ts).
(b) Every parameter set to NaN or to a value its Python problems() rejects makes
    fmi2ExitInitializationMode fail with the Python messages (numbers compared as numbers); a tunable
    parameter set invalid after initialisation is an error (the error state, the old value kept), and
    restoring the FMU state saved before it runs on as if nothing happened.
(c) Pid2Dof against the in-process Python model on random conjugate-pair poles and communication
    steps of 1, 2 or 3 samples (the generic random test perturbs p1 and p2 independently, which breaks
    the conjugate pair).
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

from tcpa_fmi.controllers import pid2dof
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
from tcpa_fmi.fmu.variables import sample_period_problems
from tests.conftest import REPO
from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu
from tests.fmus.messages import assert_same_messages

NAMES = ["AntagonisticP", "Pid2Dof", "ArmPiAw"]

# inputs: (name, value before, step time, value after); the steps fall between samples
STEPS = {
    "AntagonisticP": [("r", 0.0, 0.0205, 0.3), ("y", 0.0, 0.0605, 0.5)],
    "Pid2Dof": [("r", 0.0, 0.0105, 0.002), ("y", 0.0, 0.0405, 0.001)],
    "ArmPiAw": [("r", 0.0, 0.0105, 0.05), ("theta", 0.0, 0.0705, 0.08)],
}

ME_CASES = [
    ("AntagonisticP", {}),
    ("AntagonisticP", {"antagonistic": False, "Ts": 0.0025}),
    ("Pid2Dof", {}),
    ("Pid2Dof", {"Ts": 0.002}),
    ("ArmPiAw", {}),
    ("ArmPiAw", {"anti_windup": False, "Kp": 100.0, "Ts": 0.0015}),
]


def _outputs(name):
    slave = load_slave_class(REPO / "fmus" / name)
    return [v.name for v in slave.variables if v.causality in ("output", "local") and v.type == "Real"]


def _inputs_at(name, t):
    return {n: (after if t >= at else before) for n, before, at, after in STEPS[name]}


def _input_signal(name, stop):
    """Piecewise-constant inputs for fmpy: a repeated time is a discontinuity."""
    times = sorted({0.0, stop, *(at for _, _, at, _ in STEPS[name])})
    rows = []
    for t in times:
        before = {n: (after if t > at else b) for n, b, at, after in STEPS[name]}
        now = _inputs_at(name, t)
        rows.append((t, *before.values()))
        if now != before:
            rows.append((t, *now.values()))
    names = [n for n, *_ in STEPS[name]]
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])


@pytest.mark.parametrize("name, params", ME_CASES, ids=[f"{n}-{i}" for i, (n, _) in enumerate(ME_CASES)])
def test_model_exchange_samples_every_Ts_and_matches_co_simulation(native_fmu_dir, name, params):
    ts = params.get("Ts", 0.001)
    stop = 0.12
    outputs = _outputs(name)
    res = simulate_fmu(str(native_fmu_dir / f"{name}.fmu"), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-8, stop_time=stop, output_interval=ts / 2, start_values=params,
                       input=_input_signal(name, stop), output=outputs, record_events=True)
    times = res["time"]
    values = np.column_stack([res[n] for n in outputs])
    # held between samples: a change only from the record before an event to the one after, at k Ts
    for i in np.flatnonzero(np.any(values[1:] != values[:-1], axis=1)):
        assert times[i + 1] == times[i], f"{name}: output changed between t = {times[i]} and {times[i + 1]}"
        assert abs(times[i] / ts - round(times[i] / ts)) < 1e-9, f"{name}: output changed at t = {times[i]}"
    # after each sample's event: the co-simulation outputs of that sample
    after_event = {}
    for t, row in zip(times, values):
        k = round(t / ts)
        if abs(t / ts - k) < 1e-9:
            after_event[k] = row   # the last record at t_k is the one after the event
    n_samples = round(stop / ts)
    assert sorted(after_event) == list(range(n_samples + 1))
    cs = FmuStepper(native_fmu_dir / f"{name}.fmu", params, "cs")
    changed = 0
    try:
        previous = None
        for k in range(n_samples):
            cs.set(_inputs_at(name, k * ts))
            expected = np.array(cs.get(*outputs))
            np.testing.assert_allclose(after_event[k], expected, rtol=1e-12, atol=1e-12, err_msg=f"{name} at k = {k}")
            if previous is not None and np.any(expected != previous):
                changed += 1
            previous = expected
            cs.step(ts)
    finally:
        cs.close()
    assert changed >= 2  # the case moves the outputs


# ---- (b) parameter rejection ------------------------------------------------------------------------

INVALID = {
    "AntagonisticP": [("Kp", -1.0), ("v_max", 0.0), ("v_max", -math.inf), ("Ts", 0.0), ("Ts", math.inf)],
    "ArmPiAw": [("Kp", -400.0), ("Ki", -1.0), ("v_max", 0.0), ("Ts", -0.001), ("Kp", 0.0), ("Ki", 1e12),
                ("Ts", 16.0)],
    "Pid2Dof": [("b0", 0.0), ("a1", math.inf), ("a0", -math.inf), ("p1_re", 7.42), ("p1_im", 3.0),
                ("p2_re", 0.0), ("p2_im", 7.42), ("p3_re", 10.5), ("p3_im", 1.0), ("Ts_r", 0.0),
                ("Tf", -0.005), ("v_max", 0.0), ("Ts", 0.0), ("Tf", 1e-320), ("Ts_r", math.inf), ("p1_im", 0.0),
                ("p2_re", 1e12), ("p3_im", -1.0), ("p2_im", math.inf)],
}


def _parameter_names(name):
    slave = load_slave_class(REPO / "fmus" / name)
    return [v.name for v in slave.variables if v.causality == "parameter" and v.type == "Real"]


def _cases():
    cases = []
    for name in NAMES:
        cases += [(name, p, math.nan) for p in _parameter_names(name)]
        cases += [(name, p, value) for p, value in INVALID[name]]
    return cases


def _python_problems(name, values):
    """The Python slave's messages for these parameter values: Ts problems, then configure()'s."""
    slave = load_slave_class(REPO / "fmus" / name)(instance_name="bad")
    for key, value in values.items():
        setattr(slave, key, value)
    try:
        problems = slave.configure()
    except ParameterError as error:
        problems = list(error.problems)
    return sample_period_problems(slave.Ts) + problems


@pytest.mark.parametrize("name, parameter, value", _cases(),
                         ids=[f"{n}-{p}={v!r}" for n, p, v in _cases()])
def test_invalid_parameter_fails_initialisation_with_the_python_messages(native_fmu_dir, name, parameter, value):
    expected = _python_problems(name, {parameter: value})
    assert expected, "the case must be invalid in Python"
    fmu = LoggedFmu(native_fmu_dir / f"{name}.fmu")
    try:
        fmu.set(parameter, value)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as error:
            fmu.fmu.exitInitializationMode()
        assert error.value.status == fmi2Error
        assert_same_messages([m for m in fmu.messages if m.startswith("bad: invalid parameter")],
                             [f"bad: invalid parameter: {p}" for p in expected])
    finally:
        fmu.fmu.freeInstance()


LIVE = [("AntagonisticP", "Kp", -1.0), ("AntagonisticP", "v_max", math.nan), ("ArmPiAw", "Ki", math.nan),
        ("ArmPiAw", "Kp", 0.0), ("Pid2Dof", "p3_re", 1.0), ("Pid2Dof", "Tf", 1e-320)]


@pytest.mark.parametrize("name, parameter, value", LIVE, ids=[f"{n}-{p}={v!r}" for n, p, v in LIVE])
def test_invalid_tunable_parameter_after_initialisation_is_an_error_a_saved_state_recovers(native_fmu_dir, name,
                                                                                          parameter, value):
    path = native_fmu_dir / f"{name}.fmu"
    outputs = _outputs(name)
    bad = LoggedFmu(path)
    twin = FmuStepper(path, {}, "twin")
    expected = _python_problems(name, {parameter: value})
    try:
        bad.fmu.enterInitializationMode()
        bad.fmu.exitInitializationMode()
        vr = bad.vars[parameter].valueReference
        old = bad.fmu.getReal([vr])[0]
        for k in range(200):
            inputs = _inputs_at(name, k * 0.001)
            for key, x in inputs.items():
                bad.set(key, x)
            twin.set(inputs)
            if k == 50:
                saved = bad.fmu.getFMUstate()
                with pytest.raises(FMICallException) as error:
                    bad.set(parameter, value)
                assert error.value.status == fmi2Error
                assert_same_messages([m for m in bad.messages if m.startswith("bad: invalid parameter")],
                                     [f"bad: invalid parameter: {p}" for p in expected])
                assert bad.fmu.getReal([vr])[0] == old
                with pytest.raises(FMICallException):
                    bad.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
                assert bad.messages[-1].startswith("bad: fmi2DoStep: instance is in the error state after: ")
                bad.fmu.setFMUstate(saved)
                bad.fmu.freeFMUstate(saved)
            got = bad.fmu.getReal([bad.vars[n].valueReference for n in outputs])
            assert got == twin.get(*outputs), f"{name} at k = {k}"
            bad.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
            twin.step()
    finally:
        bad.fmu.terminate()
        bad.fmu.freeInstance()
        twin.close()


def test_sample_period_is_fixed_after_initialisation(native_fmu_dir):
    fmu = LoggedFmu(native_fmu_dir / "Pid2Dof.fmu")
    try:
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            fmu.set("Ts", 0.002)
        assert any("parameter Ts is fixed" in m for m in fmu.messages)
    finally:
        fmu.fmu.freeInstance()  # in the error state: no fmi2Terminate


# ---- (c) Pid2Dof against the Python model ------------------------------------------------------------

@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pid2dof_matches_the_python_model_on_random_conjugate_poles(native_fmu_dir, seed):
    rng = random.Random(seed)
    starts = resolve_parameters(load_slave_class(REPO / "fmus" / "Pid2Dof"))
    values = {k: starts[k] * rng.uniform(0.9, 1.1) for k in ("b0", "a1", "a0", "p1_re", "p1_im", "p3_re",
                                                               "Ts_r", "Tf", "v_max")}
    values.update(p2_re=values["p1_re"], p2_im=-values["p1_im"], p3_im=0.0, feedback=seed != 2)
    params = pid2dof.Pid2DofParams(
        b0=values["b0"], a1=values["a1"], a0=values["a0"],
        poles=(complex(values["p1_re"], values["p1_im"]), complex(values["p2_re"], values["p2_im"]),
               complex(values["p3_re"], 0.0)),
        Ts_r=values["Ts_r"], Tf=values["Tf"], v_max=values["v_max"], feedback=values["feedback"])
    ts = 0.001
    ctrl = pid2dof.design(params, ts)
    state = pid2dof.initial_state(ctrl)
    fmu = FmuStepper(native_fmu_dir / "Pid2Dof.fmu", values, "twin")
    names = ("y_ref", "u_ff", "u_fb", "u", "v1", "v2")
    worst = 0.0
    try:
        assert fmu.get("Kp", "Ki", "Kd") == [ctrl.gains.Kp, ctrl.gains.Ki, ctrl.gains.Kd]
        for k in range(1500):
            if k % 150 == 0:
                r, y, samples = rng.uniform(0.0, 3.0), rng.uniform(0.0, 3.0), rng.choice([1, 2, 3])
            fmu.set({"r": r, "y": y})
            out = pid2dof.pid2dof_output(ctrl, state, r, y)
            for got, want in zip(fmu.get(*names), (out.y_ref, out.u_ff, out.u_fb, out.u, out.v1, out.v2)):
                worst = max(worst, abs(got - want) / max(1.0, abs(want)))
            fmu.step(samples * ts)  # h = k Ts: k samples with the inputs held
            for i in range(samples):
                if i:
                    out = pid2dof.pid2dof_output(ctrl, state, r, y)
                state = pid2dof.pid2dof_update(ctrl, state, out, r, ts)
    finally:
        fmu.close()
    assert worst <= 1e-12
