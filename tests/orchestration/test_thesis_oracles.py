"""The nominal DOB, IMC, 2-DOF PID and arm loops against closed loops written here from the thesis's equations.

Each oracle below is a step-by-step NumPy/SciPy simulation of one scenario's loop, written from the thesis
(sections 3.3.1, 3.4.1, 4.2.3, 4.3) and SPEC 0/2 (controllers sampled at Ts = 1 ms, continuous blocks
stepped exactly for inputs held over the step: ``scipy.signal.cont2discrete(..., method="zoh")``), with the
master's Gauss-Seidel semantics: at t_k each block reads the outputs at t_k of the blocks before it in the
signal flow, then every block steps to t_k + h with its input held.  Nothing of ``tcpa_fmi.models``,
``.controllers`` or ``.synthesis`` is imported: the numbers come from the preset TOML files (or the thesis,
where a scenario event states a ratio), the gains of the 2-DOF PID from eqs. 49-51 solved here.  Each is
compared with ``tcpa_fmi.run`` on the built native FMUs over the whole trace, every sample; the bounds are
about 10x the error measured on this machine (stated next to each), so a change of the FMUs' arithmetic
beyond rounding fails.  The reference signal r is the one the run recorded (the Reference FMU has its own
tests): the oracles close the loop from it.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from scipy import linalg, signal

import tcpa_fmi
from tests.conftest import REPO

H = 0.001
"""Controller sample time = communication step [s] (SPEC 0)."""


def preset(name: str, table: str) -> dict:
    """The values of one table of ``tcpa_fmi/presets/<name>.toml`` (read as a file, not through the package)."""
    with open(REPO / "tcpa_fmi" / "presets" / f"{name}.toml", "rb") as f:
        return {key: entry["value"] for key, entry in tomllib.load(f)[table].items()}


class Zoh:
    """A proper G(s) = num/den stepped exactly for its input held over each step of H.

    ``output(u)`` is the value at the current sample (C x + D u), ``step(u)`` advances the state to the next.
    """

    def __init__(self, num, den):
        a, b, c, d, _ = signal.cont2discrete(signal.tf2ss(num, den), H, method="zoh")
        self.a, self.b, self.c, self.d = a, b.ravel(), c.ravel(), float(d.ravel()[0])
        self.x = np.zeros(len(self.b))

    def output(self, u: float = 0.0) -> float:
        return float(self.c @ self.x + self.d * u)

    def step(self, u: float) -> None:
        self.x = self.a @ self.x + self.b * u


class StepMean(Zoh):
    """As :class:`Zoh`, but the output is the mean of the continuous output over [t_k, t_k + H] (input held).

    With the realisation (A, B, C, D) of tf2ss: mean = C (M1 x + M2 B u)/H + D u, M1 = integral_0^H e^{A t} dt,
    M2 = integral_0^H integral_0^t e^{A s} ds dt, both read off one matrix exponential (Van Loan).
    cont2discrete keeps tf2ss's coordinates, so the state of :class:`Zoh` is that x.
    """

    def __init__(self, num, den):
        super().__init__(num, den)
        a, b, c, d = signal.tf2ss(num, den)
        n = a.shape[0]
        block = np.zeros((3 * n, 3 * n))
        block[:n, :n], block[:n, n:2 * n], block[n:2 * n, 2 * n:] = a * H, np.eye(n) * H, np.eye(n) * H
        e = linalg.expm(block)
        self.c = (c @ e[:n, n:2 * n]).ravel() / H
        self.d = float((c @ e[:n, 2 * n:] @ b).ravel()[0] / H + d.ravel()[0])


def clamp(x: float, low: float, high: float) -> float:
    return min(max(x, low), high)


# -- section 3.3: PI and PI + disturbance observer (eqs. 20-22, 26-27, 29-30) ---------------------------------

def dob_loop(r: np.ndarray, observer: bool, event_k: int) -> dict[str, np.ndarray]:
    """PI (+ DOB) on y' = -a y + b u; at sample ``event_k`` the plant becomes the forced-air model (a, b of 3.3.2).

    The DOB: d_hat = Q G^-1 y - Q u (eq. 26), Q = 1/(Tc s + 1), G = b/(s + a) the standing-air nominal model;
    u_FB = Kp e + Ki integral(e) (eq. 21 with Ki = Kp/T_I), integral by forward Euler; u_c = u_FB - d_hat (eq. 27),
    u = sat(u_c) in [u_min, u_max] (eq. 22), the applied u into Q.
    """
    ctl, standing, forced = preset("ch3_3", "dob"), preset("ch3_3_standing", "plant"), preset("ch3_3_forced", "plant")
    a, b, tc = ctl["a"], ctl["b"], ctl["Tc"]
    q_ginv, q = Zoh([1.0, a], [b * tc, b]), Zoh([1.0], [tc, 1.0])
    pa, pb = standing["a0"], standing["b0"]
    x = integral = 0.0
    out = {name: np.zeros(len(r)) for name in ("y", "u", "d_hat")}
    for k, rk in enumerate(r):
        if k == event_k:
            pa, pb = forced["a0"], forced["b0"]
        e = rk - x
        d_hat = q_ginv.output(x) - q.output() if observer else 0.0
        u = clamp(ctl["Kp"] * e + ctl["Ki"] * integral - d_hat, ctl["u_min"], ctl["u_max"])
        out["y"][k], out["u"][k], out["d_hat"][k] = x, u, d_hat
        integral += H * e
        q_ginv.step(x)
        q.step(u)
        lag = math.exp(-pa * H)
        x = lag * x + pb / pa * (1.0 - lag) * u
    return out


@pytest.fixture(scope="module")
def dob_run(fmu_build):
    return tcpa_fmi.run("ch3_3_dob", fmu_dir=fmu_build)


def test_dob_and_pi_loops_equal_the_thesis_loop_over_the_whole_trace(dob_run):
    event_k = round(dob_run.scenario.events[0].time / H)
    assert event_k == 45000
    assert len(dob_run.results) == 8
    for case, got in dob_run.results.items():
        amplitude = got["reference.r"].max()
        expected = dob_loop(got["reference.r"], observer="PI+DOB" in case, event_k=event_k)
        assert np.abs(expected["y"]).max() > 0.99 * amplitude
        # measured (amplitude 1..4 %): |dy| <= 9.1e-14 x amplitude [%], |du| <= 5.3e-12 x amplitude [V^2],
        # |d d_hat| <= 4.6e-12 x amplitude [V^2]
        np.testing.assert_allclose(got["plant.y"], expected["y"], rtol=0, atol=1e-12 * amplitude, err_msg=case)
        np.testing.assert_allclose(got["controller.u"], expected["u"], rtol=0, atol=5e-11 * amplitude, err_msg=case)
        np.testing.assert_allclose(got["controller.d_hat"], expected["d_hat"], rtol=0, atol=5e-11 * amplitude,
                                   err_msg=case)


# -- section 3.4: IMC and feedforward (eqs. 34-39) ------------------------------------------------------------

def imc_loop(r: np.ndarray, feedforward: bool, lam: float) -> dict[str, np.ndarray]:
    """IMC on the nominal plant: e_M = y - G_D u (eq. 38), u_c = G_C (r - e_M) (eq. 39), G_C = F G_D^-1 (eq. 37),
    F = 1/(lambda s + 1)^3 (eq. 36), u = sat(u_c) (eq. 35); feedforward: e_M := 0 (section 3.4.3)."""
    plant, ctl = preset("ch3_4", "plant"), preset("ch3_4", "imc")
    g_d = ([ctl["b0"]], [1.0, ctl["a2"], ctl["a1"], ctl["a0"]])
    f_den = np.polymul(np.polymul([lam, 1.0], [lam, 1.0]), [lam, 1.0])
    g_c, model = Zoh(np.array(g_d[1]) / ctl["b0"], f_den), Zoh(*g_d)
    actuator = Zoh([plant["b0"]], [1.0, plant["a2"], plant["a1"], plant["a0"]])
    out = {name: np.zeros(len(r)) for name in ("y", "u")}
    for k, rk in enumerate(r):
        y = actuator.output()
        e_m = 0.0 if feedforward else y - model.output()
        u = clamp(g_c.output(rk - e_m), ctl["u_min"], ctl["u_max"])
        out["y"][k], out["u"][k] = y, u
        g_c.step(rk - e_m)
        model.step(u)
        actuator.step(u)
    return out


@pytest.mark.parametrize("scenario", ["ch3_4_step", "ch3_4_sine", "ch3_4_lambda"])
def test_imc_and_feedforward_loops_equal_the_thesis_loop_over_the_whole_trace(fmu_build, scenario):
    run = tcpa_fmi.run(scenario, fmu_dir=fmu_build)
    assert run.results
    for case, got in run.results.items():
        lam = float(case.removeprefix("lambda-")) if case.startswith("lambda-") else preset("ch3_4", "imc")["lambda"]
        expected = imc_loop(got["reference.r"], feedforward=case.startswith("controller-FF"), lam=lam)
        assert np.abs(expected["y"]).max() > 1.9
        # measured: |dy| <= 4.6e-11 % (ch3_4_sine at 0.1 Hz; 2.5e-11 ch3_4_step, 8.3e-12 ch3_4_lambda),
        # |du| <= 1.1e-11 V^2
        np.testing.assert_allclose(got["plant.y"], expected["y"], rtol=0, atol=5e-10, err_msg=case)
        np.testing.assert_allclose(got["controller.u"], expected["u"], rtol=0, atol=1e-10, err_msg=case)


# -- section 4.2.3: 2-DOF PID on the antagonistic pair (eqs. 40-53) -------------------------------------------

def pole_placement_gains(b0: float, a1: float, a0: float, poles) -> tuple[float, float, float]:
    """Kp, Ki, Kd of eqs. 49-51: s^3 + (a1 + b0 Kd) s^2 + (a0 + b0 Kp) s + b0 Ki = (s - p1)(s - p2)(s - p3)."""
    c = np.real(np.poly(poles))
    return (c[2] - a0) / b0, c[3] / b0, (c[1] - a1) / b0


def pid2dof_loop(r: np.ndarray, feedback: bool) -> dict[str, np.ndarray]:
    """2-DOF PID on the nominal pair: y = G_FY/2 (f1 - f2), f_i = G_VF v_i, G_VF = G_VY/G_FY (SPEC 1.3).

    y_ref = G_r r (eq. 44), G_r = 1/(Ts_r s + 1)^2; u_FF = G_OL^-1 G_r r (eqs. 46-47), its output the mean over
    the step (its 1/(b0 Ts_r^2) high-frequency gain would feed a held spike's start for the whole step);
    u_FB = Kp e + Ki integral(e) + Kd s/(Tf s + 1) e on e = y_ref - y (eqs. 48, 52), integral by forward Euler;
    u = sat(u_FF + u_FB) in [-v_max, v_max], v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) (eq. 40).
    The force blocks are biproper (f_i at t_k from v_i at t_k), the mechanics gets f1 - f2 at t_k held.
    """
    ctl, force, mech = preset("ch4_2", "pid2dof"), preset("ch4_2", "force"), preset("ch4_2", "mechanics")
    assert mech["noise_sigma"] == 0.0
    poles = [complex(ctl[f"p{i}_re"], ctl[f"p{i}_im"]) for i in (1, 2, 3)]
    kp, ki, kd = pole_placement_gains(ctl["b0"], ctl["a1"], ctl["a0"], poles)
    v_max = ctl["v_max"]
    g_r_den = np.polymul([ctl["Ts_r"], 1.0], [ctl["Ts_r"], 1.0])
    g_r, g_ff = Zoh([1.0], g_r_den), StepMean(np.array([1.0, ctl["a1"], ctl["a0"]]) / ctl["b0"], g_r_den)
    derivative = Zoh([kd, 0.0], [ctl["Tf"], 1.0])
    g_fy_den = [1.0, force["a1_fy"], force["a0_fy"]]
    g_vf = (force["b0_vy"] / force["b0_fy"] * np.array(g_fy_den), [1.0, force["a1_vy"], force["a0_vy"]])
    force1, force2 = Zoh(*g_vf), Zoh(*g_vf)
    mechanics = Zoh([mech["b0_fy"] / mech["elements"]], [1.0, mech["a1_fy"], mech["a0_fy"]])
    out = {name: np.zeros(len(r)) for name in ("y", "u", "y_ref")}
    integral = 0.0
    for k, rk in enumerate(r):
        y, y_ref = mechanics.output(), g_r.output()
        e = y_ref - y
        u_fb = kp * e + ki * integral + derivative.output(e) if feedback else 0.0
        u = clamp(g_ff.output(rk) + u_fb, -v_max, v_max)
        v1, v2 = clamp(u, 0.0, v_max), clamp(-u, 0.0, v_max)
        f_diff = force1.output(v1) - force2.output(v2)
        out["y"][k], out["u"][k], out["y_ref"][k] = y, u, y_ref
        integral += H * e
        for block, value in ((g_r, rk), (g_ff, rk), (derivative, e), (force1, v1), (force2, v2),
                             (mechanics, f_diff)):
            block.step(value)
    out["gains"] = np.array([kp, ki, kd])
    return out


@pytest.fixture(scope="module")
def pid2dof_run(fmu_build):
    """ch4_2_2dof on the nominal pair the controller was designed for (preset ch4_2: no sensor noise)."""
    return tcpa_fmi.run("ch4_2_2dof", fmu_dir=fmu_build,
                        presets={"force1": "ch4_2", "force2": "ch4_2", "mechanics": "ch4_2"})


# measured: FF |dy| 8.3e-9 %, |du| 2.3e-8 V (open loop: the plant's rounding accumulates in its slow pole);
# 2-DOF PID |dy| 2.0e-11 %, |du| 7.3e-11 V
PID2DOF_BOUNDS = {"controller-FF": (1e-7, 2e-7), "controller-2DOF-PID": (2e-10, 7e-10)}


@pytest.mark.parametrize("case", sorted(PID2DOF_BOUNDS))
def test_pid2dof_and_feedforward_loops_equal_the_thesis_loop_over_the_whole_trace(pid2dof_run, case):
    got = pid2dof_run.results[case]
    expected = pid2dof_loop(got["reference.r"], feedback=case.endswith("PID"))
    # the FMU's designed gains are eqs. 49-51's (SPEC 2.6: 81.010, 362.84, 4.0305)
    np.testing.assert_allclose([got[f"controller.{g}"][-1] for g in ("Kp", "Ki", "Kd")], expected["gains"],
                               rtol=1e-12)
    np.testing.assert_allclose(expected["gains"], [81.010, 362.84, 4.0305], rtol=5e-5)
    assert np.abs(expected["y"]).max() > 2.9
    y_bound, u_bound = PID2DOF_BOUNDS[case]
    np.testing.assert_allclose(got["controller.y_ref"], expected["y_ref"], rtol=0, atol=1e-13)  # measured 1.1e-14
    np.testing.assert_allclose(got["mechanics.y"], expected["y"], rtol=0, atol=y_bound)
    np.testing.assert_allclose(got["controller.u"], expected["u"], rtol=0, atol=u_bound)


# -- section 4.3: the arm (eqs. 54, 57, 61) under PI with and without anti-windup ----------------------------

def arm_loop(r: np.ndarray, anti_windup: bool, substeps: int = 5) -> dict[str, np.ndarray]:
    """The link of eq. 57 with both actuators (eq. 54) as loads through the constraint y1 = r_p theta = -y2 (eq. 61).

    m_a y_i'' + d y_i' + k y_i = f_i - f_ci and (J + m l^2) theta'' + c theta' + m g l sin(theta) = r_p (f_c1 - f_c2)
    with y_1 = r_p theta = -y_2 give f_c1 - f_c2 = f1 - f2 - 2 r_p (m_a r_p theta'' + d r_p theta' + k r_p theta):
    one ODE in theta, integrated by classical RK4 with ``substeps`` steps per H, f1, f2 held over the step.
    Generated forces tau_th f' + f = K_f v^2 (preset ch4_3_arm), stepped exactly; PI-AW of section 4.3.2
    (eq. 16 anti-windup, u in [-v_max, v_max], split as eq. 40).
    """
    p, act, ctl = preset("ch4_3_arm", "arm"), preset("ch4_3_arm", "actuator"), preset("ch4_3_arm", "arm_pi_aw")
    r_p = p["r_p"]
    inertia = p["J"] + p["m"] * p["l"] ** 2 + 2 * p["m_a"] * r_p ** 2
    damping = p["c"] + 2 * p["d"] * r_p ** 2
    stiffness = 2 * p["k"] * r_p ** 2
    gravity = p["m"] * p["g"] * p["l"]

    def acceleration(theta: float, omega: float, torque: float) -> float:
        return (torque - damping * omega - stiffness * theta - gravity * math.sin(theta)) / inertia

    kp, ki, v_max = ctl["Kp"], ctl["Ki"], ctl["v_max"]
    lag, dt = math.exp(-H / act["tau_th"]), H / substeps
    theta, omega, f1, f2, integral = p["theta0"], 0.0, 0.0, 0.0, 0.0
    out = {name: np.zeros(len(r)) for name in ("theta", "u")}
    for k, rk in enumerate(r):
        e = rk - theta
        u_c = kp * e + ki * integral
        u = clamp(u_c, -v_max, v_max)
        out["theta"][k], out["u"][k] = theta, u
        integral += H * (e - (u_c - u) / kp if anti_windup else e)
        torque = r_p * (f1 - f2)
        for _ in range(substeps):
            k1t, k1w = omega, acceleration(theta, omega, torque)
            k2t, k2w = omega + dt / 2 * k1w, acceleration(theta + dt / 2 * k1t, omega + dt / 2 * k1w, torque)
            k3t, k3w = omega + dt / 2 * k2w, acceleration(theta + dt / 2 * k2t, omega + dt / 2 * k2w, torque)
            k4t, k4w = omega + dt * k3w, acceleration(theta + dt * k3t, omega + dt * k3w, torque)
            theta += dt / 6 * (k1t + 2 * k2t + 2 * k3t + k4t)
            omega += dt / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
        f1 = lag * f1 + (1 - lag) * act["K_f"] * clamp(u, 0.0, v_max) ** 2
        f2 = lag * f2 + (1 - lag) * act["K_f"] * clamp(-u, 0.0, v_max) ** 2
    return out


@pytest.fixture(scope="module")
def arm_run(fmu_build):
    return tcpa_fmi.run("ch4_3_arm", fmu_dir=fmu_build)


@pytest.mark.parametrize("case", ["controller-PI-AW", "controller-PI"])
def test_arm_loops_equal_the_thesis_arm_over_the_whole_trace(arm_run, case):
    got = arm_run.results[case]
    expected = arm_loop(got["reference.r"], anti_windup=case.endswith("AW"))
    assert np.abs(expected["theta"]).max() > 0.19
    assert np.abs(expected["u"]).max() == 10.0  # the pulse edges saturate (Fig. 63)
    # measured with 5 RK4 steps per ms here (the FMU takes its own): |dtheta| <= 1.7e-14 rad, |du| <= 4.2e-12 V
    # (with 2 steps per ms 4.5e-13 rad and 1.05e-10 V: the difference is this RK4's truncation error)
    np.testing.assert_allclose(got["arm.theta"], expected["theta"], rtol=0, atol=2e-13)
    np.testing.assert_allclose(got["controller.u"], expected["u"], rtol=0, atol=4e-11)
