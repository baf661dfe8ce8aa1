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
for h Ki/Kp >= 2 (:func:`anti_windup_problems`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.controllers.saturation import saturate, voltage_from_power
from tcpa_fmi.errors import ParameterError


class PiOutput(NamedTuple):
    """Controller outputs of one sample."""

    u_c: float
    """Computed (unsaturated) control signal [V^2]."""
    u: float
    """Saturated control signal [V^2]."""
    v: float
    """Voltage to apply [V]: sqrt(u) with the compensator, else u."""


@dataclass(frozen=True)
class PiParams:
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

    def problems(self, Ts: float | None = None) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid).

        Parameters
        ----------
        Ts : float, optional
            Sample time [s]; given, the anti-windup loop is checked for it too
            (:func:`anti_windup_problems`).
        """
        found = []
        for name in ("Kp", "Ki", "u_min", "u_max"):
            value = getattr(self, name)
            if math.isnan(value) or (name in ("Kp", "Ki") and not math.isfinite(value)):
                found.append(f"{name} = {value!r} must be a finite number")
        if found:
            return found
        if self.Kp < 0:
            found.append(f"Kp = {self.Kp!r} must be >= 0")
        if self.Ki < 0:
            found.append(f"Ki = {self.Ki!r} must be >= 0")
        if self.anti_windup and self.Kp == 0:
            found.append("Kp = 0 with anti_windup = true: eq. 16 divides by Kp")
        if not self.u_max > self.u_min:
            found.append(f"u_max = {self.u_max!r} must be greater than u_min = {self.u_min!r}")
        if self.sqrt_compensation and self.u_min < 0:
            found.append(f"u_min = {self.u_min!r} must be >= 0 with sqrt_compensation = true")
        if self.anti_windup and Ts is not None:
            found += anti_windup_problems(self.Kp, self.Ki, Ts)
        return found

    def validated(self) -> "PiParams":
        """Return self, or raise :class:`ParameterError` listing every problem."""
        found = self.problems()
        if found:
            raise ParameterError(found)
        return self


def anti_windup_problems(Kp: float, Ki: float, Ts: float) -> list[str]:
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
    Ts : float
        Sample time [s]: the ME sample period, the nominal CS step.
    """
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
