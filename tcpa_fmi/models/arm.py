"""One-link robot arm driven by two antagonistic TCPAs (SPEC 1.4; thesis section 4.3.1, eqs. 54-62).

Link (eq. 57), theta the link angle from the hanging equilibrium [rad]:

    (J + m l^2) theta'' + c theta' + m g l sin(theta) = tau,   tau = r_p (f_c1 - f_c2),

with f_c,i the cable tension of actuator i on the pulley of radius r_p.
Actuator i (eqs. 54-56) is a mass-spring-damper driven by its generated force
f_i, m_a y_i'' + d y_i' + k y_i = f_i - f_c,i, its contraction y_i imposed by
the constraint of eq. 61: y_1 = r_p theta, y_2 = -r_p theta (actuator 1
contracts when theta grows, actuator 2 is stretched by the same amount).

Resolving the constraint (eq. 62: the constraint force lambda is the cable
tension) eliminates f_c,i: f_c1 - f_c2 = f1 - f2 - 2 r_p (m_a theta'' + d theta' + k r_p theta),
so the arm with both actuators is one ODE in theta,

    J_eq theta'' + c_eq theta' + k_eq theta + m g l sin(theta) = r_p (f1 - f2),
    J_eq = J + m l^2 + 2 m_a r_p^2,   c_eq = c + 2 d r_p^2,   k_eq = 2 k r_p^2,

driven by the two generated forces only.  The arm FMU therefore takes f1, f2
(the outputs of two :class:`ActuatorParams` force models) and returns theta,
omega and the imposed contractions, all functions of the state: there is no
algebraic loop between the FMUs.  The cables are assumed pretensioned so that
both stay taut (the tensions of the linear model may then be of either sign
around the pretension).

It is integrated with classical fixed-step RK4 in plain floats, f1 and f2
held over the step, with internal steps of at most :data:`MAX_STEP` and short
enough that h |lambda| <= 0.25 for the fastest rate of the linearised arm
(:attr:`ArmParams.rate`; for the preset MAX_STEP is the shorter limit).  Parameters
needing more than :data:`MAX_SUBSTEPS` steps per 1 ms are refused.

Generated force (eq. 56 with the first-order thermal lag of the Yip-Niemeyer
structure, SPEC 1.1): Joule heating with power p = v^2 raises the element's
temperature with one time constant tau_th and the force follows it,

    tau_th f_i' + f_i = K_f v_i^2,

so that y_i = G_FY f_i with G_FY = 1/(m_a s^2 + d s + k) (eq. 54) gives
G_PY = K_f / ((tau_th s + 1)(m_a s^2 + d s + k)), the structure of the
chapter-3 model ``ch3_2``.  Stepped exactly (ZOH of p).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked
from tcpa_fmi.models.lti import DiscreteStateSpace, zoh_discretize

MAX_STEP = 2.5e-4
"""Largest RK4 step [s] inside a communication step (4 per 1 ms step)."""
MAX_SUBSTEPS = 10_000
"""Most RK4 steps per 1 ms step: parameters whose rate needs more are refused."""
_RK4_RATE_STEP = 0.25
"""Largest h |lambda| of the fastest mode per RK4 step."""
_CAP_STEP = 0.001
"""The step [s] :data:`MAX_SUBSTEPS` refers to (the 1 ms communication step)."""
ACTUATOR_LENGTH_MM = 100.0
"""Length of each TCPA [mm]: the contraction in % equals the contraction in mm (SPEC 0)."""


@dataclass(frozen=True)
class ArmParams(Checked):
    """Parameters of the arm with its two actuators' mechanics.

    Attributes
    ----------
    J : float
        Moment of inertia of the link about its centre of mass [kg m^2], >= 0.
    m : float
        Link mass [kg], >= 0.
    l : float
        Distance pivot -> centre of mass [m], >= 0.
    c : float
        Viscous friction of the pivot [N m s/rad], >= 0.
    g : float
        Gravitational acceleration [m/s^2], >= 0 (0 for an arm moving in a horizontal plane).
    r_p : float
        Pulley radius [m], > 0.
    m_a : float
        Moving mass of each actuator [kg], >= 0 (eq. 54).
    d : float
        Damping of each actuator [N s/m], >= 0 (eq. 54).
    k : float
        Stiffness of each actuator [N/m], >= 0 (eq. 54).
    theta0 : float
        Initial angle [rad] (at rest).
    """

    J: float = 1.7e-5
    m: float = 0.02
    l: float = 0.05
    c: float = 1.0e-3
    g: float = 9.81
    r_p: float = 0.005
    m_a: float = 0.001
    d: float = 0.5
    k: float = 82.0
    theta0: float = 0.0

    bounds = (
        *(Bound(name, ">= 0") for name in ("J", "m", "l", "c", "g")), Bound("r_p"),
        *(Bound(name, ">= 0") for name in ("m_a", "d", "k")), Bound("theta0"),
        Bound("r_p", "> 0", " (the pulley transmits the actuator forces)"),
    )

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        found = super().problems()
        if not found and self.inertia <= 0:
            found.append(f"J = {self.J!r}, m = {self.m!r}, l = {self.l!r}, m_a = {self.m_a!r}: "
                         "the equivalent inertia J + m l^2 + 2 m_a r_p^2 must be > 0")
        if not found and not _CAP_STEP * self.rate / _RK4_RATE_STEP <= MAX_SUBSTEPS:  # nan (inf/inf) too
            found.append(f"c = {self.c!r}, d = {self.d!r}, k = {self.k!r}, g = {self.g!r}, J = {self.J!r}, "
                         f"m = {self.m!r}, l = {self.l!r}, m_a = {self.m_a!r}, r_p = {self.r_p!r}: the rate "
                         f"c_eq/J_eq + sqrt((k_eq + m g l)/J_eq) = {self.rate!r} 1/s needs more than "
                         f"{MAX_SUBSTEPS} RK4 steps per 1 ms step")
        return found

    @property
    def inertia(self) -> float:
        """J_eq = J + m l^2 + 2 m_a r_p^2 [kg m^2]."""
        return self.J + self.m * self.l ** 2 + 2.0 * self.m_a * self.r_p ** 2

    @property
    def damping(self) -> float:
        """c_eq = c + 2 d r_p^2 [N m s/rad]."""
        return self.c + 2.0 * self.d * self.r_p ** 2

    @property
    def stiffness(self) -> float:
        """k_eq = 2 k r_p^2 [N m/rad]."""
        return 2.0 * self.k * self.r_p ** 2

    @property
    def gravity_torque(self) -> float:
        """m g l [N m]."""
        return self.m * self.g * self.l

    @property
    def rate(self) -> float:
        """Upper bound c_eq/J_eq + sqrt((k_eq + m g l)/J_eq) [1/s] of |lambda| of the arm linearised anywhere.

        The linearisation at theta has the stiffness k_eq + m g l cos(theta) <= k_eq + m g l.
        """
        inertia = self.inertia
        return self.damping / inertia + math.sqrt((self.stiffness + self.gravity_torque) / inertia)


class ArmState(NamedTuple):
    """Arm state."""

    theta: float
    """Link angle [rad], 0 hanging straight down."""
    omega: float
    """Angular velocity [rad/s]."""


def initial_state(params: ArmParams) -> ArmState:
    """At rest at ``theta0``."""
    return ArmState(params.theta0, 0.0)


def acceleration(params: ArmParams, theta: float, omega: float, f1: float, f2: float) -> float:
    """theta'' [rad/s^2] for generated forces ``f1``, ``f2`` [N]."""
    torque = params.r_p * (f1 - f2)
    return (torque - params.damping * omega - params.stiffness * theta
            - params.gravity_torque * math.sin(theta)) / params.inertia


def arm_step(params: ArmParams, state: ArmState, f1: float, f2: float, h: float) -> ArmState:
    """Advance the arm by ``h`` [s] with the forces ``f1``, ``f2`` [N] held (RK4, steps <= MAX_STEP).

    The steps are also short enough that h |lambda| <= 0.25 for :attr:`ArmParams.rate`.
    """
    n = max(1, math.ceil(h / MAX_STEP - 1e-9), math.ceil(h * params.rate / _RK4_RATE_STEP))
    dt = h / n
    theta, omega = state
    acc = acceleration
    for _ in range(n):
        k1t, k1w = omega, acc(params, theta, omega, f1, f2)
        t2, w2 = theta + 0.5 * dt * k1t, omega + 0.5 * dt * k1w
        k2t, k2w = w2, acc(params, t2, w2, f1, f2)
        t3, w3 = theta + 0.5 * dt * k2t, omega + 0.5 * dt * k2w
        k3t, k3w = w3, acc(params, t3, w3, f1, f2)
        t4, w4 = theta + dt * k3t, omega + dt * k3w
        k4t, k4w = w4, acc(params, t4, w4, f1, f2)
        theta += dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
        omega += dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
    return ArmState(theta, omega)


def displacements(params: ArmParams, theta: float) -> tuple[float, float]:
    """Contractions imposed on the actuators (eq. 61), y1 = r_p theta, y2 = -r_p theta, in % of 100 mm (= mm)."""
    y1 = params.r_p * 1000.0 * theta
    return y1, -y1


def energy(params: ArmParams, state: ArmState) -> float:
    """Mechanical energy [J]: kinetic + gravity (0 hanging down) + both actuator springs."""
    theta, omega = state
    return (0.5 * params.inertia * omega ** 2 + params.gravity_torque * (1.0 - math.cos(theta))
            + 0.5 * params.stiffness * theta ** 2)


def equilibrium(params: ArmParams, force_difference: float, tol: float = 1e-13) -> float:
    """Angle [rad] where r_p (f1 - f2) = k_eq theta + m g l sin(theta), |theta| < pi/2 (Newton).

    Parameters
    ----------
    force_difference : float
        f1 - f2 [N], held constant.
    """
    torque = params.r_p * force_difference
    theta = torque / (params.stiffness + params.gravity_torque)
    for _ in range(100):
        f = params.stiffness * theta + params.gravity_torque * math.sin(theta) - torque
        theta_new = theta - f / (params.stiffness + params.gravity_torque * math.cos(theta))
        if abs(theta_new - theta) < tol:
            return theta_new
        theta = theta_new
    return theta


@dataclass(frozen=True)
class ActuatorParams(Checked):
    """Generated-force model of one arm actuator: tau_th f' + f = K_f v^2.

    Attributes
    ----------
    K_f : float
        Static force per squared volt [N/V^2], > 0.
    tau_th : float
        Thermal time constant [s], > 0.
    """

    K_f: float = 0.01
    tau_th: float = 2.67

    bounds = (Bound("K_f", "> 0", together=True), Bound("tau_th", "> 0", together=True))


def actuator_system(params: ActuatorParams, dt: float) -> DiscreteStateSpace:
    """Exact ZOH discretisation of K_f / (tau_th s + 1) from p = v^2 [V^2] to f [N], for ``dt`` [s]."""
    return zoh_discretize((params.K_f,), (params.tau_th, 1.0), dt)
