"""Chapter-4 FMUs (TcpaForce, AntagonisticMechanics, AntagonisticP, Pid2Dof, ArmDynamics, ArmActuator,
ArmPiAw): validation, equality with the in-process models, parameter rejection, coexisting instances."""

from __future__ import annotations

import math

import pytest
from fmpy.validation import validate_fmu

from tcpa_fmi.controllers import antagonistic_p, arm_pi_aw, pid2dof
from tcpa_fmi.synthesis import pole_placement
from tcpa_fmi.models import antagonistic, arm
from tcpa_fmi.models.noise import NoiseGenerator
from tcpa_fmi.presets import load_preset
from tests.fmus.fmu_stepper import FmuStepper
from tests.fmus.test_lab_plant_dob_imc_fmus import initialisation_refusal

DT = 0.001
STEPS = 3000
NAMES = ["TcpaForce", "AntagonisticMechanics", "AntagonisticP", "Pid2Dof", "ArmDynamics", "ArmActuator", "ArmPiAw"]


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_fmu_validates(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


def wave(k: int, amplitude: float, period: float, offset: float = 0.0) -> float:
    """A test input: sine plus a square wave, so both smooth and stepped inputs are exercised."""
    t = k * DT
    return offset + amplitude * (0.6 * math.sin(2 * math.pi * t / period) + (0.4 if (t % period) < period / 2 else -0.4))


# -- in-process twins: inputs at sample k -> expected outputs ---------------------------------

def twin_force(start):
    system = antagonistic.force_system(antagonistic.ForceParams(**load_preset("ch4_2", "force")), DT)
    x = system.zero_state()
    while True:
        inputs = yield
        v = inputs["v"]
        yield {"f": system.output(x, v)}
        x = system.step(x, v)


def twin_mechanics(start):
    values = {**load_preset("ch4_2", "mechanics"), **start}
    params = antagonistic.MechanicsParams(**values)
    system = antagonistic.mechanics_system(params, DT)
    rng = NoiseGenerator(params.seed)
    x, noise = system.zero_state(), antagonistic.sensor_noise(rng, params.noise_sigma)
    while True:
        inputs = yield
        y = system.output(x)
        yield {"y_true": y, "y": y + noise}
        x = system.step(x, antagonistic.net_force(inputs["f1"], inputs["f2"], inputs["f_load"], params.elements))
        noise = antagonistic.sensor_noise(rng, params.noise_sigma)


def twin_p(start):
    params = antagonistic_p.AntagonisticPParams(**{**load_preset("ch4_2", "antagonistic_p"), **start})
    while True:
        inputs = yield
        out = antagonistic_p.antagonistic_p_output(params, inputs["r"], inputs["y"])
        yield {"u": out.u, "v1": out.v1, "v2": out.v2}


def twin_pid(start):
    values = {**load_preset("ch4_2", "pid2dof"), **start}
    poles = tuple(complex(values.pop(f"p{i}_re"), values.pop(f"p{i}_im")) for i in (1, 2, 3))
    ctrl = pid2dof.design(pid2dof.Pid2DofParams(poles=poles, **values), DT)
    state = pid2dof.initial_state(ctrl)
    while True:
        inputs = yield
        out = pid2dof.pid2dof_output(ctrl, state, inputs["r"], inputs["y"])
        yield {"u": out.u, "v1": out.v1, "v2": out.v2, "y_ref": out.y_ref, "u_ff": out.u_ff, "u_fb": out.u_fb,
               "Kp": ctrl.gains.Kp, "Ki": ctrl.gains.Ki, "Kd": ctrl.gains.Kd}
        state = pid2dof.pid2dof_update(ctrl, state, out, inputs["r"], DT)


def twin_arm(start):
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), **start})
    state = arm.initial_state(params)
    while True:
        inputs = yield
        y1, y2 = arm.displacements(params, state.theta)
        yield {"theta": state.theta, "omega": state.omega, "y1": y1, "y2": y2}
        state = arm.arm_step(params, state, inputs["f1"], inputs["f2"], DT)


def twin_actuator(start):
    system = arm.actuator_system(arm.ActuatorParams(**load_preset("ch4_3_arm", "actuator")), DT)
    x = system.zero_state()
    while True:
        inputs = yield
        p = inputs["v"] ** 2
        yield {"f": system.output(x), "p": p}
        x = system.step(x, p)


def twin_arm_pi(start):
    params = arm_pi_aw.ArmPiAwParams(**{**load_preset("ch4_3_arm", "arm_pi_aw"), **start})
    integral = 0.0
    while True:
        inputs = yield
        out = arm_pi_aw.arm_pi_aw_output(params, integral, inputs["r"], inputs["theta"])
        yield {"u_c": out.u_c, "u": out.u, "v1": out.v1, "v2": out.v2}
        integral = arm_pi_aw.arm_pi_aw_update(params, integral, out, inputs["r"], inputs["theta"], DT)


CASES = {
    "TcpaForce": (twin_force, {}, {"v": lambda k: wave(k, 8.0, 0.7, 2.0)}),
    "AntagonisticMechanics-pair-noise": (twin_mechanics, {"noise_sigma": 0.002, "seed": 5},
                                         {"f1": lambda k: wave(k, 0.5, 0.9, 0.3), "f2": lambda k: wave(k, 0.3, 1.3, 0.2),
                                          "f_load": lambda k: -0.05}),
    "AntagonisticMechanics-single": (twin_mechanics, {"elements": 1},
                                     {"f1": lambda k: wave(k, 0.5, 0.9, 0.3), "f2": lambda k: 0.7,
                                      "f_load": lambda k: 0.0}),
    "AntagonisticP": (twin_p, {}, {"r": lambda k: wave(k, 2.0, 1.1, 1.0), "y": lambda k: wave(k, 1.5, 0.7, 1.0)}),
    "AntagonisticP-single": (twin_p, {"antagonistic": False},
                             {"r": lambda k: wave(k, 2.0, 1.1, 1.0), "y": lambda k: wave(k, 1.5, 0.7, 1.0)}),
    "Pid2Dof": (twin_pid, {}, {"r": lambda k: wave(k, 1.0, 1.7, 1.5), "y": lambda k: wave(k, 0.1, 0.5, 1.4)}),
    "Pid2Dof-ff-only": (twin_pid, {"feedback": False, "p3_re": -20.0},
                        {"r": lambda k: wave(k, 1.0, 1.7, 1.5), "y": lambda k: wave(k, 0.1, 0.5, 1.4)}),
    "ArmDynamics": (twin_arm, {"theta0": 0.1},
                    {"f1": lambda k: wave(k, 0.6, 1.2, 0.5), "f2": lambda k: wave(k, 0.4, 0.8, 0.2)}),
    "ArmActuator": (twin_actuator, {}, {"v": lambda k: wave(k, 6.0, 0.9, 4.0)}),
    "ArmPiAw": (twin_arm_pi, {}, {"r": lambda k: wave(k, 0.2, 1.5, 0.1), "theta": lambda k: wave(k, 0.05, 0.4, 0.1)}),
    "ArmPiAw-no-aw": (twin_arm_pi, {"anti_windup": False},
                      {"r": lambda k: wave(k, 0.2, 1.5, 0.1), "theta": lambda k: wave(k, 0.05, 0.4, 0.1)}),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_fmu_equals_in_process_model(fmu_dir, case):
    twin_factory, start, signals = CASES[case]
    fmu = FmuStepper(fmu_dir / f"{case.split('-')[0]}.fmu", start)
    twin = twin_factory(start)
    next(twin)
    worst, spread = 0.0, {}
    try:
        for k in range(STEPS):
            inputs = {name: f(k) for name, f in signals.items()}
            fmu.set(inputs)
            want = twin.send(inputs)
            got = dict(zip(want, fmu.get(*want)))
            for name, value in want.items():
                worst = max(worst, abs(got[name] - value) / max(1.0, abs(value)))
                lo, hi = spread.get(name, (value, value))
                spread[name] = (min(lo, value), max(hi, value))
            next(twin)
            fmu.step(DT)
        assert worst < 1e-9
        # the comparison is not vacuous: some output moved
        assert max(hi - lo for lo, hi in spread.values()) > 1e-3
    finally:
        fmu.close()


def test_pid2dof_exposes_the_placed_gains(fmu_dir):
    fmu = FmuStepper(fmu_dir / "Pid2Dof.fmu")
    try:
        kp, ki, kd = fmu.get("Kp", "Ki", "Kd")
        want = pole_placement.pid_gains(pole_placement.OpenLoopModel(), pole_placement.THESIS_POLES)
        assert (f"{kp:.4g}", f"{ki:.4g}", f"{kd:.4g}") == ("81.01", "362.8", "4.031")
        assert (kp, ki, kd) == pytest.approx((want.Kp, want.Ki, want.Kd), rel=1e-12)
    finally:
        fmu.close()


BAD = [
    ("TcpaForce", "b0_fy", 0.0, "b0_fy"),
    ("TcpaForce", "a0_vy", -7.7, "a0_vy"),
    ("AntagonisticMechanics", "elements", 3, "elements"),
    ("AntagonisticMechanics", "noise_sigma", -0.01, "noise_sigma"),
    ("AntagonisticP", "v_max", 0.0, "v_max"),
    ("Pid2Dof", "p3_re", 10.5, "left half plane"),
    ("Pid2Dof", "p1_im", 3.0, "conjugate"),
    ("Pid2Dof", "Ts_r", 0.0, "Ts_r"),
    ("ArmDynamics", "r_p", 0.0, "r_p"),
    ("ArmDynamics", "l", -0.05, "l ="),
    ("ArmDynamics", "J", -1e-5, "J ="),
    ("ArmActuator", "tau_th", 0.0, "tau_th"),
    ("ArmPiAw", "Kp", -400.0, "Kp"),
]


@pytest.mark.parametrize("name, variable, value, fragment", BAD, ids=[f"{n}-{v}" for n, v, _, _ in BAD])
def test_invalid_parameter_fails_initialisation_with_a_message(fmu_dir, name, variable, value, fragment):
    messages = initialisation_refusal(fmu_dir / f"{name}.fmu", variable, value)
    assert any("invalid parameter" in m and fragment in m for m in messages), messages


COEXIST = [("AntagonisticMechanics", {"noise_sigma": 0.01, "seed": 3}, {"noise_sigma": 0.01, "seed": 4}, "y",
            {"f1": 0.3}),
           ("ArmDynamics", {"theta0": 0.1}, {"theta0": -0.2}, "theta", {}),
           ("Pid2Dof", {}, {"p3_re": -30.0}, "Kp", {"r": 1.0})]


@pytest.mark.parametrize("name, first_start, second_start, output, inputs", COEXIST, ids=[c[0] for c in COEXIST])
def test_two_instances_coexist(fmu_dir, name, first_start, second_start, output, inputs):
    path = fmu_dir / f"{name}.fmu"
    first = FmuStepper(path, first_start, instance_name="first")
    second = FmuStepper(path, second_start, instance_name="second")
    alone = FmuStepper(path, first_start, instance_name="alone")
    try:
        for fmu in (first, second, alone):
            fmu.set(inputs)
        for _ in range(200):
            for fmu in (first, second, alone):
                fmu.step(DT)
        a, b, c = first.get(output)[0], second.get(output)[0], alone.get(output)[0]
        assert a != b
        assert a == c  # the second instance did not disturb the first
    finally:
        for fmu in (first, second, alone):
            fmu.close()
