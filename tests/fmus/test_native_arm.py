"""Native ArmDynamics and ArmActuator: model exchange against the continuous equations, parameter rejection.

- ArmDynamics in ME (CVode) with a force step matches a tight ``solve_ivp`` of
  the Python equations (:func:`tcpa_fmi.models.arm.acceleration`);
- ArmActuator in ME with a voltage step matches ``scipy.signal.lsim`` of
  K_f / (tau_th s + 1) driven by p = v^2;
- every parameter set to NaN or to a value ``problems()`` rejects makes
  fmi2ExitInitializationMode fail with the Python message text; a tunable
  parameter set invalid after initialisation fails and the FMU runs on with
  the old value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from scipy.integrate import solve_ivp

from tcpa_fmi.models import arm
from tcpa_fmi.presets import load_preset
from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu
from tests.fmus.messages import assert_same_messages

STOP = 5.0
INTERVAL = 0.01
T_STEP = 0.5


def _step_input(names, before, after):
    """Inputs ``names`` at ``before`` until T_STEP, then ``after`` (a discontinuity FMPy turns into an event)."""
    rows = [(0.0, *before), (T_STEP, *before), (T_STEP, *after), (STOP, *after)]
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])


def _simulate_me(fmu, start_values, signals, outputs):
    return simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                        stop_time=STOP, output_interval=INTERVAL, start_values=start_values, input=signals,
                        output=outputs)


def _assert_within_range(actual, expected, name, tol=1e-4):
    span = max(float(np.ptp(expected)), 1e-12)
    error = float(np.max(np.abs(actual - expected)))
    assert error <= tol * span, f"{name}: max error {error:.3g} > {tol} x range {span:.3g}"


# ---- (a) model exchange against the continuous response ------------------------------------------


def test_arm_me_matches_solve_ivp_of_the_python_equations(native_fmu_dir):
    # a large initial angle, so that sin(theta) is far from theta, then a force step
    theta0, forces = 0.8, (1.5, 0.3)
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), "theta0": theta0})
    res = _simulate_me(native_fmu_dir / "ArmDynamics.fmu", {"theta0": theta0},
                       _step_input(("f1", "f2"), (0.0, 0.0), forces), ["theta", "omega", "y1", "y2"])

    def rhs(f1, f2):
        return lambda t, x: (x[1], arm.acceleration(params, x[0], x[1], f1, f2))

    first = solve_ivp(rhs(0.0, 0.0), (0.0, T_STEP), arm.initial_state(params), method="DOP853",
                      rtol=1e-12, atol=1e-14, dense_output=True)
    second = solve_ivp(rhs(*forces), (T_STEP, STOP), first.y[:, -1], method="DOP853",
                       rtol=1e-12, atol=1e-14, dense_output=True)
    t = res["time"]
    # the states are continuous at the input step: either segment's value there is the same
    expected = np.where(t <= T_STEP, first.sol(np.minimum(t, T_STEP)), second.sol(np.maximum(t, T_STEP)))
    theta, omega = expected
    y1 = params.r_p * 1000.0 * theta
    assert float(np.ptp(theta)) > 0.5  # the response swings far into the nonlinear range
    _assert_within_range(res["theta"], theta, "theta")
    _assert_within_range(res["omega"], omega, "omega")
    _assert_within_range(res["y1"], y1, "y1")
    _assert_within_range(res["y2"], -y1, "y2")


def test_actuator_me_matches_lsim_of_the_thermal_lag(native_fmu_dir):
    K_f, tau_th, v = 0.012, 0.8, 8.0
    res = _simulate_me(native_fmu_dir / "ArmActuator.fmu", {"K_f": K_f, "tau_th": tau_th},
                       _step_input(("v",), (0.0,), (v,)), ["f", "p"])
    grid = np.round(np.arange(0.0, STOP + INTERVAL / 2, INTERVAL), 10)
    p = np.where(grid >= T_STEP, v * v, 0.0)  # held over [t_k, t_k+1): the exact ZOH response
    _, f_expected, _ = scipy.signal.lsim(([K_f], [tau_th, 1.0]), p, grid, interp=False)
    t = res["time"]
    # one row per grid point: the last one at a time (the one after an event)
    rows = [int(np.flatnonzero(np.isclose(t, tk, rtol=0, atol=1e-9))[-1]) for tk in grid]
    assert float(np.ptp(f_expected)) > 0.5
    _assert_within_range(res["f"][rows], f_expected, "f")
    np.testing.assert_array_equal(res["p"][rows], p)


# ---- (b) invalid parameters ----------------------------------------------------------------------

ARM_PRESET = load_preset("ch4_3_arm", "arm")
ACTUATOR_PRESET = load_preset("ch4_3_arm", "actuator")
ARM_INVALID = ([({name: math.nan}) for name in ARM_PRESET]
               + [({name: -1.0}) for name in ("J", "m", "l", "c", "g", "m_a", "d", "k", "r_p")]
               + [{"r_p": 0.0}, {"theta0": math.inf}, {"J": 0.0, "m": 0.0, "m_a": 0.0}]
               # rates needing more than MAX_SUBSTEPS RK4 steps per 1 ms step (J printed as 0.0002: see below)
               + [{"c": 1e12, "J": 2e-4}, {"d": 1e12, "J": 2e-4}, {"g": 1e13, "J": 2e-4}])
ACTUATOR_INVALID = ([{name: math.nan} for name in ACTUATOR_PRESET]
                    + [{name: value} for name in ACTUATOR_PRESET for value in (0.0, -1.0, math.inf)])
CASES = ([("ArmDynamics", case, arm.ArmParams) for case in ARM_INVALID]
         + [("ArmActuator", case, arm.ActuatorParams) for case in ACTUATOR_INVALID])


def _case_id(case):
    name, values, _ = case
    return name + "-" + ",".join(f"{k}={v!r}" for k, v in values.items())


def _expected_messages(params_class, preset, values):
    problems = params_class(**{**preset, **values}).problems()
    assert problems, f"{values} is valid for {params_class.__name__}"
    return [f"bad: invalid parameter: {p}" for p in problems]


@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_invalid_parameter_fails_initialisation_with_the_python_message(native_fmu_dir, case):
    name, values, params_class = case
    preset = ARM_PRESET if name == "ArmDynamics" else ACTUATOR_PRESET
    fmu = LoggedFmu(native_fmu_dir / f"{name}.fmu")
    try:
        for var, value in values.items():
            fmu.set(var, value)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as error:
            fmu.fmu.exitInitializationMode()
        assert error.value.status == fmi2Error
        assert_same_messages(fmu.messages, _expected_messages(params_class, preset, values))
    finally:
        fmu.fmu.freeInstance()


def test_rate_message_names_the_preset_inertia_with_its_value(native_fmu_dir):
    values = {"c": 1e12}
    fmu = LoggedFmu(native_fmu_dir / "ArmDynamics.fmu")
    try:
        fmu.set("c", 1e12)
        fmu.fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            fmu.fmu.exitInitializationMode()
        assert_same_messages(fmu.messages, _expected_messages(arm.ArmParams, ARM_PRESET, values))
    finally:
        fmu.fmu.freeInstance()


TUNABLE = [("ArmDynamics", "r_p", -0.005, {"f1": 0.6, "f2": 0.1}, ("theta", "omega", "y1", "y2")),
           ("ArmDynamics", "m", math.nan, {"f1": 0.6, "f2": 0.1}, ("theta", "omega", "y1", "y2")),
           ("ArmActuator", "tau_th", 0.0, {"v": 8.0}, ("f", "p")),
           ("ArmActuator", "K_f", -0.01, {"v": 8.0}, ("f", "p"))]


@pytest.mark.parametrize("name, parameter, value, inputs, outputs", TUNABLE,
                         ids=[f"{t[0]}-{t[1]}={t[2]!r}" for t in TUNABLE])
def test_invalid_tunable_parameter_after_initialisation_is_an_error_a_saved_state_recovers(
        native_fmu_dir, name, parameter, value, inputs, outputs):
    params_class, preset = ((arm.ArmParams, ARM_PRESET) if name == "ArmDynamics"
                            else (arm.ActuatorParams, ACTUATOR_PRESET))
    # FMPy's logger proxy is process-global: the last instance created gets every message, so the
    # instance whose messages are checked comes last
    untouched = FmuStepper(native_fmu_dir / f"{name}.fmu", instance_name="good")
    changed = LoggedFmu(native_fmu_dir / f"{name}.fmu")
    try:
        changed.fmu.enterInitializationMode()
        changed.fmu.exitInitializationMode()
        untouched.set(inputs)
        for var, v in inputs.items():
            changed.set(var, v)
        vrs = [changed.vars[o].valueReference for o in outputs]
        for k in range(600):
            if k == 300:
                saved = changed.fmu.getFMUstate()
                with pytest.raises(FMICallException) as error:
                    changed.set(parameter, value)
                assert error.value.status == fmi2Error
                assert_same_messages(changed.messages, _expected_messages(params_class, preset, {parameter: value}))
                assert changed.fmu.getReal([changed.vars[parameter].valueReference]) == [preset[parameter]]
                with pytest.raises(FMICallException):
                    changed.fmu.doStep(currentCommunicationPoint=untouched.time, communicationStepSize=0.001)
                assert changed.messages[-1].startswith("bad: fmi2DoStep: instance is in the error state after: ")
                changed.fmu.setFMUstate(saved)
                changed.fmu.freeFMUstate(saved)
            a, b = changed.fmu.getReal(vrs), untouched.get(*outputs)
            assert a == b, f"step {k}"
            changed.fmu.doStep(currentCommunicationPoint=untouched.time, communicationStepSize=0.001)
            untouched.step()
        assert any(abs(x) > 0.0 for x in a)  # the FMU moved on after the rejected set
    finally:
        untouched.close()
        changed.fmu.terminate()
        changed.fmu.freeInstance()


def test_fixed_parameter_cannot_change_after_initialisation(native_fmu_dir):
    fmu = LoggedFmu(native_fmu_dir / "ArmDynamics.fmu")
    try:
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        with pytest.raises(FMICallException) as error:
            fmu.set("theta0", 0.3)
        assert error.value.status == fmi2Error
        assert fmu.messages == ["bad: parameter theta0 is fixed: it cannot change after initialisation"]
        assert fmu.fmu.getReal([fmu.vars["theta0"].valueReference]) == [ARM_PRESET["theta0"]]
    finally:
        fmu.fmu.freeInstance()  # in the error state: no fmi2Terminate
