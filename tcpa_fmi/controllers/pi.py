"""PI and PI with anti-windup (SPEC 2.1; thesis eqs. 13-16).

At each sample k (step h):

    e   = r - y
    u_c = Kp e + Ki I                       computed control signal [V^2]
    u   = sat(u_c) in [u_min, u_max]        applied power (eq. 14)
    v   = sqrt(u)                            inverse Joule compensator (eq. 13), or v = u if off
    z   = e - (u_c - u) / Kp                 with anti-windup (eq. 16), z = e without
    I  <- I + h z                            forward-Euler integral, so u_c depends on r, y of
                                             the current sample only through Kp e

While the output is saturated the anti-windup feedback turns the integrand
into z = (u_sat - Ki I)/Kp: the integral term stops growing with the error
and settles at the saturation limit instead of winding up.  Sampled every h
this loop, I <- I + h (u_sat - Ki I)/Kp, has the pole 1 - h Ki/Kp and diverges
for h Ki/Kp >= 2 (:func:`anti_windup_problems`).  h is the block's sample
period ``Ts`` in co-simulation and model exchange alike: the FMU samples at
Ts whatever the communication step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked, greater, show
from tcpa_fmi.controllers.saturation import saturate, voltage_from_power


@dataclass(frozen=True)
class PiParams(Checked):
    """Parameters of the PI / PI-AW controller.

    Attributes
    ----------
    Kp : float
        Proportional gain [V^2/%], >= 0 (> 0 with anti-windup).
    Ki : float
        Integral gain [V^2/(% s)], >= 0.
    u_min, u_max : float
        Saturation limits of u [V^2], u_min < u_max.
    anti_windup : bool
        Use the anti-windup feedback of eq. 16.
    sqrt_compensation : bool
        Output v = sqrt(u) (eq. 13); needs u_min >= 0.
    """

    Kp: float = 80.0
    Ki: float = 20.0
    u_min: float = 0.0
    u_max: float = 100.0
    anti_windup: bool = True
    sqrt_compensation: bool = True
    bounds = (
        Bound("Kp", ">= 0", finite="a finite number"), Bound("Ki", ">= 0", finite="a finite number"),
        Bound("u_min", allow_infinite=True, finite="a finite number"),
        Bound("u_max", allow_infinite=True, finite="a finite number"),
        lambda p: anti_windup_gain_problems(p.Kp, p.anti_windup),
        greater("u_max", "u_min"),
        lambda p: ([f"u_min = {show(p.u_min)} must be >= 0 with sqrt_compensation = true"]
                   if p.sqrt_compensation and p.u_min < 0 else []),
    )

    def problems(self, Ts: float | None = None) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid).

        Parameters
        ----------
        Ts : float, optional
            Sample time [s]; given, the anti-windup loop is checked for it too
            (:func:`anti_windup_problems`).
        """
        return super().problems() + anti_windup_problems(self.Kp, self.Ki, Ts, self.anti_windup)


class PiOutput(NamedTuple):
    """Controller outputs of one sample."""

    u_c: float
    """Computed (unsaturated) control signal [V^2]."""
    u: float
    """Saturated control signal [V^2]."""
    v: float
    """Voltage to apply [V]: sqrt(u) with the compensator, else u."""


def anti_windup_gain_problems(Kp: float, anti_windup: bool) -> list[str]:
    """Kp = 0 with the anti-windup of eq. 16, which divides by Kp (empty otherwise)."""
    return ["Kp = 0 with anti_windup = true: eq. 16 divides by Kp"] if anti_windup and Kp == 0 else []


def anti_windup_problems(Kp: float, Ki: float, Ts: float | None, anti_windup: bool = True) -> list[str]:
    """Why the anti-windup loop of eq. 16 sampled every ``Ts`` diverges (empty if it converges).

    While u saturates, z = e - (u_c - u)/Kp with u_c = Kp e + Ki I makes the
    integrator update I <- I + Ts (u - Ki I)/Kp (the DOB's u_c = u_FB - d_hat adds
    d_hat to u, and d_hat does not depend on I): a first-order loop with the pole
    1 - Ts Ki/Kp, which alternates and grows for Ts Ki/Kp >= 2.  Values that other
    checks refuse (Kp <= 0, Ki < 0, non-finite, Ts not > 0) give no problem here.

    Parameters
    ----------
    Kp : float
        Proportional gain [V^2/%], or [V/rad] for the arm.
    Ki : float
        Integral gain [V^2/(% s)], or [V/(rad s)].
    Ts : float or None
        Sample period [s] of the block, the same in co-simulation and model exchange
        (None: not known, no problem).
    anti_windup : bool
        Whether the anti-windup is on (off: no problem).
    """
    if not anti_windup or Ts is None:
        return []
    if not (math.isfinite(Kp) and Kp > 0 and math.isfinite(Ki) and Ki >= 0 and math.isfinite(Ts) and Ts > 0):
        return []
    ratio = Ts * Ki / Kp
    if ratio >= 2.0:
        return [f"Ki = {Ki!r}, Kp = {Kp!r}, Ts = {Ts!r} with anti_windup = true: Ts Ki/Kp = {ratio!r} must be < 2, "
                "or the anti-windup loop of eq. 16 (pole 1 - Ts Ki/Kp while u saturates) diverges"]
    return []


def pi_output(params: PiParams, integral: float, r: float, y: float) -> PiOutput:
    """Outputs at the current sample.

    Parameters
    ----------
    params : PiParams
    integral : float
        Integrator state I [% s].
    r, y : float
        Reference and measured displacement [%].
    """
    u_c = params.Kp * (r - y) + params.Ki * integral
    u = saturate(u_c, params.u_min, params.u_max)
    v = voltage_from_power(u) if params.sqrt_compensation else u
    return PiOutput(u_c, u, v)


def pi_update(params: PiParams, integral: float, out: PiOutput, r: float, y: float, dt: float) -> float:
    """Integrator state at the next sample.

    Parameters
    ----------
    params : PiParams
    integral : float
        Integrator state I [% s] at this sample.
    out : PiOutput
        This sample's outputs, from :func:`pi_output`.
    r, y : float
        Reference and measured displacement [%] at this sample.
    dt : float
        Sample time [s].
    """
    z = r - y
    if params.anti_windup:
        z -= (out.u_c - out.u) / params.Kp
    return integral + dt * z
