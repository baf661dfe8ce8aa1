"""Robot arm (SPEC 1.4) and its PI-AW closed loop (SPEC 2.7).

The expected values are computed here, by hand, from the preset file and SPEC 1.4's equations: the link
(J + m l^2) theta'' + c theta' + m g l sin(theta) = r_p (f1 - f2) (eq. 57) carries two actuators, each a
mass-damper-spring m_a y'' + d y' + k y (eq. 54) moved by y_i = +/- r_p theta (eq. 61), so each adds r_p^2
times its coefficients to the link's:

    J_eq = J + m l^2 + 2 m_a r_p^2,   c_eq = c + 2 d r_p^2,   k_eq = 2 k r_p^2,

and the small-angle natural frequency is sqrt((k_eq + m g l) / J_eq) (14.4 rad/s, the preset's comment).
"""

import math
import tomllib

import control
import numpy as np
import pytest
from scipy.optimize import brentq

from tcpa_fmi.controllers import arm_pi_aw
from tcpa_fmi.models import arm
from tcpa_fmi.presets import load_preset
from tests.conftest import REPO

H = 0.001
PARAMS = arm.ArmParams(**load_preset("ch4_3_arm", "arm"))
ACTUATOR = arm.ActuatorParams(**load_preset("ch4_3_arm", "actuator"))

_PRESET = tomllib.loads((REPO / "tcpa_fmi" / "presets" / "ch4_3_arm.toml").read_text(encoding="utf-8"))
_ARM = {name: entry["value"] for name, entry in _PRESET["arm"].items()}
J_EQ = _ARM["J"] + _ARM["m"] * _ARM["l"] ** 2 + 2 * _ARM["m_a"] * _ARM["r_p"] ** 2  # [kg m^2]
C_EQ = _ARM["c"] + 2 * _ARM["d"] * _ARM["r_p"] ** 2  # [N m s/rad]
K_EQ = 2 * _ARM["k"] * _ARM["r_p"] ** 2  # [N m/rad]
MGL = _ARM["m"] * _ARM["g"] * _ARM["l"]  # [N m]
OMEGA_N = math.sqrt((K_EQ + MGL) / J_EQ)  # [rad/s]
ZETA = C_EQ / (2 * math.sqrt((K_EQ + MGL) * J_EQ))


def test_hand_computed_arm_is_the_one_the_preset_describes():
    """The preset's comment: resonance 14.4 rad/s damped with zeta = 0.53; J_eq = 6.705e-5 kg m^2 by hand."""
    assert J_EQ == pytest.approx(1.7e-5 + 0.02 * 0.05 ** 2 + 2 * 0.001 * 0.005 ** 2, rel=1e-15)
    assert J_EQ == pytest.approx(6.705e-5, rel=1e-12) and K_EQ == pytest.approx(4.1e-3, rel=1e-12)
    assert OMEGA_N == pytest.approx(14.4, abs=0.05) and ZETA == pytest.approx(0.53, abs=0.005)


def test_undamped_small_oscillation_has_the_natural_frequency():
    """c = d = 0, theta0 = 1e-4 rad: the zero crossings over 10 s give sqrt((k_eq + m g l) / J_eq) to 1e-7.

    Measured 6e-10 relative (RK4 at 0.25 ms, crossings interpolated linearly): the bound leaves 160x; a 1 %
    error of J_eq or of k_eq + m g l moves the frequency by 0.5 %.
    """
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), "c": 0.0, "d": 0.0, "theta0": 1e-4})
    state, theta = arm.initial_state(params), [params.theta0]
    for _ in range(10_000):
        state = arm.arm_step(params, state, 0.0, 0.0, H)
        theta.append(state.theta)
    theta = np.array(theta)
    k = np.flatnonzero(np.sign(theta[:-1]) != np.sign(theta[1:]))
    crossings = (k + theta[k] / (theta[k] - theta[k + 1])) * H
    omega = math.pi * (len(crossings) - 1) / (crossings[-1] - crossings[0])
    assert len(crossings) > 40
    assert omega == pytest.approx(OMEGA_N, rel=1e-7)


def test_small_angle_step_matches_the_linear_model():
    force = 1e-4  # N: theta ~ 4e-5 rad, sin(theta) - theta ~ 1e-14
    t = np.arange(0, 3001) * H
    _, want = control.step_response(control.tf([_ARM["r_p"]], [J_EQ, C_EQ, K_EQ + MGL]) * force, t)
    state, got = arm.initial_state(PARAMS), [0.0]
    for _ in range(3000):
        state = arm.arm_step(PARAMS, state, force, 0.0, H)
        got.append(state.theta)
    # measured 2e-10 of the peak (RK4 at 0.25 ms against python-control's exact ZOH response): 50x margin
    np.testing.assert_allclose(got, want, atol=1e-8 * np.max(np.abs(want)))


def energy(state: arm.ArmState) -> float:
    """Kinetic + gravity (0 hanging down) + both actuator springs [J], by hand."""
    theta, omega = state
    return 0.5 * J_EQ * omega ** 2 + MGL * (1 - math.cos(theta)) + 0.5 * K_EQ * theta ** 2


def test_energy_is_conserved_without_damping():
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), "c": 0.0, "d": 0.0, "theta0": 0.8})
    state = arm.initial_state(params)
    e0 = energy(state)
    for _ in range(10000):
        state = arm.arm_step(params, state, 0.0, 0.0, H)
    assert abs(energy(state) - e0) < 1e-8 * e0


def test_damping_dissipates_energy():
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), "theta0": 0.5})
    state = arm.initial_state(params)
    energies = []
    for _ in range(2000):
        state = arm.arm_step(params, state, 0.0, 0.0, H)
        energies.append(energy(state))
    assert all(b <= a + 1e-15 for a, b in zip(energies, energies[1:]))


@pytest.mark.parametrize("force", [0.2, 0.9, -0.5], ids=["small", "large", "negative"])
def test_settles_at_the_static_equilibrium(force):
    state = arm.initial_state(PARAMS)
    for _ in range(20000):
        state = arm.arm_step(PARAMS, state, max(force, 0.0), max(-force, 0.0), H)
    want = brentq(lambda theta: K_EQ * theta + MGL * math.sin(theta) - _ARM["r_p"] * force, -1.5, 1.5, xtol=1e-15)
    assert state.theta == pytest.approx(want, rel=1e-6)


def test_displacements_follow_the_constraint():
    y1, y2 = arm.displacements(PARAMS, 0.2)
    assert y1 == pytest.approx(1000 * _ARM["r_p"] * 0.2) and y2 == -y1  # [mm]: r_p theta (eq. 61)


@pytest.mark.parametrize("field, value", [("J", -1e-5), ("l", -0.05), ("r_p", 0.0), ("r_p", -0.005),
                                           ("m", float("inf"))],
                         ids=["J_negative", "l_negative", "r_p_zero", "r_p_negative", "m_inf"])
def test_invalid_arm_parameters_are_named(field, value):
    problems = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), field: value}).problems()
    assert problems and field in problems[0]


def test_zero_inertia_is_rejected():
    problems = arm.ArmParams(J=0.0, m=0.0, m_a=0.0).problems()
    assert problems and "inertia" in problems[0]


def test_actuator_force_is_a_first_order_lag_of_v_squared():
    system = arm.actuator_system(ACTUATOR, H)
    x = system.zero_state()
    for _ in range(int(ACTUATOR.tau_th / H)):
        x = system.step(x, 10.0 ** 2)
    assert system.output(x) == pytest.approx(ACTUATOR.K_f * 100 * (1 - math.exp(-1)), rel=1e-9)


def closed_loop(amplitude: float, anti_windup: bool, T: float = 60.0):
    """PI-AW + two ArmActuator force models + the arm; angle step at t = 1 s."""
    ctrl = arm_pi_aw.ArmPiAwParams(**{**load_preset("ch4_3_arm", "arm_pi_aw"), "anti_windup": anti_windup})
    actuator = arm.actuator_system(ACTUATOR, H)
    state, integral = arm.initial_state(PARAMS), 0.0
    x1, x2 = actuator.zero_state(), actuator.zero_state()
    theta, u = [], []
    for k in range(int(T / H)):
        r = amplitude if k * H >= 1.0 else 0.0
        f1, f2 = actuator.output(x1), actuator.output(x2)
        out = arm_pi_aw.arm_pi_aw_output(ctrl, integral, r, state.theta)
        integral = arm_pi_aw.arm_pi_aw_update(ctrl, integral, out, r, state.theta, H)
        x1, x2 = actuator.step(x1, out.v1 ** 2), actuator.step(x2, out.v2 ** 2)
        state = arm.arm_step(PARAMS, state, f1, f2, H)
        theta.append(state.theta)
        u.append(out.u)
    return np.array(theta), np.array(u)


@pytest.fixture(scope="module")
def step_runs():
    return {aw: closed_loop(0.2, aw) for aw in (True, False)}


def test_pi_aw_saturates_at_the_step_edge(step_runs):
    _, u = step_runs[True]
    assert np.all(u[1000:1500] == 10.0)


def test_pi_aw_settles_with_zero_steady_state_error_and_small_overshoot(step_runs):
    theta, _ = step_runs[True]
    overshoot = (theta.max() - 0.2) / 0.2
    assert overshoot < 0.05
    assert abs(theta[-1] - 0.2) < 1e-3 * 0.2
    assert abs(theta[-1] - 0.2) < 0.2 * abs(theta[30000] - 0.2)  # the error keeps shrinking


def test_without_anti_windup_the_arm_overshoots_more(step_runs):
    with_aw = step_runs[True][0].max()
    without = step_runs[False][0].max()
    assert without - 0.2 > 0.03 * 0.2
    assert without > with_aw + 0.02 * 0.2


@pytest.mark.parametrize("params, name", [
    (arm_pi_aw.ArmPiAwParams(Kp=-1.0), "Kp"),
    (arm_pi_aw.ArmPiAwParams(Ki=float("nan")), "Ki"),
    (arm_pi_aw.ArmPiAwParams(v_max=0.0), "v_max"),
    (arm_pi_aw.ArmPiAwParams(Kp=0.0), "Kp"),
], ids=["Kp_negative", "Ki_nan", "v_max_zero", "Kp_zero_aw"])
def test_invalid_controller_parameters_are_named(params, name):
    problems = params.problems()
    assert problems and name in problems[0]


def test_preset_keeps_four_rk4_steps_per_ms():
    assert H * PARAMS.rate / 0.25 < 1.0  # the 0.25 ms MAX_STEP decides: 4 steps per 1 ms as before


def test_stiff_damping_gets_enough_rk4_steps():
    # c = 5 N m s/rad: c_eq/J_eq = 7.5e4 1/s; four RK4 steps per 1 ms have h lambda = 19 and diverge.
    # With the rate's steps the overdamped arm creeps back from theta0 without overshoot.
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), "c": 5.0, "theta0": 0.5})
    assert params.problems() == []
    state, thetas = arm.initial_state(params), []
    for _ in range(100):
        state = arm.arm_step(params, state, 0.0, 0.0, H)
        thetas.append(state.theta)
    assert all(0.0 < b <= a <= 0.5 for a, b in zip(thetas, thetas[1:]))


@pytest.mark.parametrize("field", ["c", "d", "g"])
def test_rates_beyond_the_step_cap_are_refused_naming_the_parameters(field):
    problems = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), field: 1e12}).problems()
    assert len(problems) == 1 and f"more than {arm.MAX_SUBSTEPS} RK4 steps" in problems[0]
    assert all(f"{name} = " in problems[0] for name in ("c", "d", "k", "g", "J", "m", "l", "m_a", "r_p"))


def test_stiff_actuators_below_the_step_cap_are_accepted():
    params = arm.ArmParams(**{**load_preset("ch4_3_arm", "arm"), "k": 1e12})  # rate 8.6e5 1/s
    assert params.problems() == []
    assert 1000 < H * params.rate / 0.25 <= arm.MAX_SUBSTEPS


@pytest.mark.parametrize("Ki, refused", [(1.99 * 400.0 / H, False), (2.0 * 400.0 / H, True), (1e12, True)],
                         ids=["below", "at", "huge"])
def test_pi_aw_refuses_a_diverging_anti_windup_loop(Ki, refused):
    params = arm_pi_aw.ArmPiAwParams(Kp=400.0, Ki=Ki)
    problems = params.problems(H)
    assert bool(problems) == refused
    if refused:
        assert all(f"{name} = " in problems[0] for name in ("Ki", "Kp", "Ts"))
    assert params.problems() == []  # without a sample time there is no loop to check
    assert arm_pi_aw.ArmPiAwParams(Kp=400.0, Ki=Ki, anti_windup=False).problems(H) == []
