"""PI control with anti-windup of the antagonistic robot arm (SPEC 2.7; thesis section 4.3.2, Fig. 62).

The PI-AW of chapter 3 (eqs. 14-16, :mod:`tcpa_fmi.controllers.pi`) on the
link angle, with the antagonistic split of eq. 40 instead of the square-root
compensator.  At each sample k (step h):

    e   = r - theta                              angle error [rad]
    u_c = Kp e + Ki I                            computed control signal [V]
    u   = sat(u_c) in [-v_max, v_max]            (eq. 40, v_min = -v_max)
    v1  = clamp(u, 0, v_max),  v2 = clamp(-u, 0, v_max)
    z   = e - (u_c - u)/Kp                       with anti-windup (eq. 16), z = e without
    I  <- I + h z

Actuator 1 pulls theta positive (counter-clockwise), actuator 2 negative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked
from tcpa_fmi.controllers.antagonistic_p import split
from tcpa_fmi.controllers.pi import anti_windup_gain_problems, anti_windup_problems


@dataclass(frozen=True)
class ArmPiAwParams(Checked):
    """Parameters of the arm PI-AW controller.

    Attributes
    ----------
    Kp : float
        Proportional gain [V/rad], > 0 with anti-windup, >= 0 without.
    Ki : float
        Integral gain [V/(rad s)], >= 0.
    v_max : float
        Voltage limit of each actuator [V], > 0.
    anti_windup : bool
        Use the anti-windup feedback of eq. 16.
    """

    Kp: float = 400.0
    Ki: float = 50.0
    v_max: float = 10.0
    anti_windup: bool = True
    bounds = (
        Bound("Kp", ">= 0", together=True), Bound("Ki", ">= 0", together=True), Bound("v_max", "> 0", together=True),
        lambda p: anti_windup_gain_problems(p.Kp, p.anti_windup),
    )

    def problems(self, Ts: float | None = None) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid).

        Parameters
        ----------
        Ts : float, optional
            Sample time [s]; given, the anti-windup loop is checked for it too
            (:func:`tcpa_fmi.controllers.pi.anti_windup_problems`).
        """
        return super().problems() + anti_windup_problems(self.Kp, self.Ki, Ts, self.anti_windup)


class ArmPiAwOutput(NamedTuple):
    """Controller outputs of one sample [V]."""

    u_c: float
    """Computed (unsaturated) control signal."""
    u: float
    """Saturated control signal, u = v1 - v2."""
    v1: float
    """Voltage of actuator 1 (positive torque)."""
    v2: float
    """Voltage of actuator 2 (negative torque)."""


def arm_pi_aw_output(params: ArmPiAwParams, integral: float, r: float, theta: float) -> ArmPiAwOutput:
    """Outputs at the current sample.

    Parameters
    ----------
    params : ArmPiAwParams
    integral : float
        Integrator state I [rad s].
    r, theta : float
        Reference and measured link angle [rad].
    """
    u_c = params.Kp * (r - theta) + params.Ki * integral
    return ArmPiAwOutput(u_c, *split(u_c, params.v_max))


def arm_pi_aw_update(params: ArmPiAwParams, integral: float, out: ArmPiAwOutput,
                     r: float, theta: float, dt: float) -> float:
    """Integrator state [rad s] at the next sample (``dt`` [s]); ``out`` from :func:`arm_pi_aw_output`."""
    z = r - theta
    if params.anti_windup:
        z -= (out.u_c - out.u) / params.Kp
    return integral + dt * z
