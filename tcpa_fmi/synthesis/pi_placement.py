"""PI design by pole placement on a first-order model (thesis 3.3; SPEC 7).

On G_1(s) = b/(s + a) the PI C(s) = Kp + Ki/s in unity feedback gives

    T(s) = b (Kp s + Ki) / (s^2 + (a + b Kp) s + b Ki),

so the closed-loop poles p1, p2 (real or a conjugate pair) fix the gains:

    Kp = (-(p1 + p2) - a) / b,     Ki = p1 p2 / b.

The thesis's Kp = 25, Ki = 2 on ``ch3_3_standing`` (a = 0.1399, b = 0.09062)
place s^2 + 2.40540 s + 0.18124: poles -0.0779 and -2.3275; the PI zero
-Ki/Kp = -0.08 nearly cancels the slow one, hence no overshoot (SPEC 2.2).

From a settling-time target alone the design places the PI zero on the plant
pole (Ki/Kp = a), which cancels it exactly and leaves the first-order closed
loop T = b Kp/(s + b Kp): no overshoot in the linear loop, 2 % settling time
ln(50)/(b Kp), i.e. poles -a and -ln(50)/ts.  An overshoot target is not a
pole choice here (the PI zero would add overshoot to any damped pair): it is
checked on the full model by the verification.  For a model of higher order
the first-order model is its dominant pole (:mod:`tcpa_fmi.synthesis.reduction`),
or :func:`gains_for_phase_margin` works on the full model.  Plain NumPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tcpa_fmi.errors import ParameterError

LN50 = math.log(50.0)
"""2 % settling time of exp(-sigma t) in units of 1/sigma."""


@dataclass(frozen=True)
class PiGains:
    """PI gains.

    Attributes
    ----------
    Kp : float
        Proportional gain [V^2/%].
    Ki : float
        Integral gain [V^2/(% s)].
    """

    Kp: float
    Ki: float


def pole_problems(poles: Sequence[complex], count: int = 2, tol: float = 1e-9) -> list[str]:
    """Why ``poles`` cannot be the closed-loop poles of a real controller (empty if they can)."""
    poles = [complex(p) for p in poles]
    if len(poles) != count:
        return [f"poles: {len(poles)} given, this design places exactly {count}"]
    found = [f"pole {p:.6g} must be finite" for p in poles if not (math.isfinite(p.real) and math.isfinite(p.imag))]
    if found:
        return found
    found = [f"pole {p:.6g} is not in the open left half plane: the closed loop would be unstable"
             for p in poles if p.real >= 0]
    coefficients = np.poly(np.array(poles))
    if np.max(np.abs(coefficients.imag)) > tol * max(1.0, float(np.max(np.abs(coefficients)))):
        found.append(f"poles {', '.join(f'{p:.6g}' for p in poles)} are not closed under complex conjugation: "
                     "the gains would not be real")
    return found


def gains_from_poles(a: float, b: float, poles: Sequence[complex]) -> PiGains:
    """PI gains placing the closed loop of b/(s + a) at ``poles`` [1/s] (two, conjugate-closed).

    Raises
    ------
    ParameterError
        If b = 0 or the poles are not two stable, conjugate-closed values.
    """
    found = ([] if b != 0 and math.isfinite(b) else [f"b = {b!r}: the model has no input, the gains divide by b"])
    found += pole_problems(poles)
    if found:
        raise ParameterError(found)
    p1, p2 = (complex(p) for p in poles)
    return PiGains(Kp=(-(p1 + p2).real - a) / b, Ki=(p1 * p2).real / b)


def poles_from_gains(a: float, b: float, gains: PiGains) -> tuple[complex, complex]:
    """Closed-loop poles [1/s] of b/(s + a) with the PI ``gains``, slowest first."""
    roots = np.roots([1.0, a + b * gains.Kp, b * gains.Ki])
    return tuple(sorted((complex(r) for r in roots), key=lambda p: (abs(p.real), p.imag)))  # type: ignore[return-value]


def poles_for_settling_time(a: float, settling_time: float) -> tuple[complex, complex]:
    """Closed-loop poles [1/s] -a and -ln(50)/ts: the PI zero on the plant pole, 2 % settling in ``settling_time`` [s]."""
    if not (math.isfinite(settling_time) and settling_time > 0):
        raise ParameterError([f"settling_time = {settling_time!r} s must be > 0"])
    return complex(-a), complex(-LN50 / settling_time)


def gains_for_phase_margin(num: Sequence[float], den: Sequence[float], crossover: float,
                           phase_margin_deg: float = 60.0) -> PiGains:
    """PI gains giving |L(j wc)| = 1 and the phase margin at ``crossover`` on the full model.

    MATLAB ``pidtune``'s rule (a phase-margin target at a chosen crossover): with
    C(j w) = Kp - j Ki/w, L(j wc) = -exp(j PM) gives C(j wc) = -exp(j PM)/G(j wc).

    Parameters
    ----------
    num, den : sequence of float
        G(s), descending powers of s.
    crossover : float
        Gain crossover frequency wc [rad/s], > 0.
    phase_margin_deg : float
        Phase margin at wc [deg].

    Raises
    ------
    ParameterError
        If the crossover cannot have that margin with Kp, Ki >= 0.
    """
    if not (math.isfinite(crossover) and crossover > 0):
        raise ParameterError([f"crossover = {crossover!r} rad/s must be > 0"])
    s = 1j * crossover
    g = np.polyval(num, s) / np.polyval(den, s)
    c = -np.exp(1j * math.radians(phase_margin_deg)) / g
    kp, ki = float(c.real), float(-crossover * c.imag)
    if kp <= 0 or ki < 0:
        raise ParameterError([f"crossover = {crossover!r} rad/s with phase margin {phase_margin_deg!r} deg needs "
                              f"Kp = {kp:.6g}, Ki = {ki:.6g}: a PI has Kp > 0, Ki >= 0; choose a lower crossover"])
    return PiGains(Kp=kp, Ki=ki)
