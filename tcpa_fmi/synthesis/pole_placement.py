"""2-DOF PID design for the antagonistic actuator (SPEC 2.6; thesis eqs. 44-53).

Model (eq. 45), the antagonistic voltage -> displacement model
G_OL = G_VY / 2:

    G_OL(s) = b0 / (s^2 + a1 s + a0),   b0 = 6.3809/2, a1 = 12.49, a0 = 7.709.

PID G_PID = Kp + Ki/s + Kd s (eq. 48) in unity feedback gives the closed-loop
characteristic polynomial

    s^3 + (a1 + b0 Kd) s^2 + (a0 + b0 Kp) s + b0 Ki,

and matching it to (s - p1)(s - p2)(s - p3) gives eqs. 49-51:

    Kp = (p1 p2 + p2 p3 + p1 p3 - a0) / b0
    Kd = (-p1 - p2 - p3 - a1) / b0
    Ki = -p1 p2 p3 / b0.

For the thesis's poles (-10.5 +/- 10.5 i)/sqrt(2) and -10.5 this is
Kp = 81.010, Ki = 362.84, Kd = 4.0305 (the thesis prints Kp = 81.001: a digit
slip; Ki and Kd match).

Feedforward (eqs. 44, 46): G_r = 1/(Ts_r s + 1)^2 and
G_FF = G_OL^-1 G_r = (s^2 + a1 s + a0) / (b0 (Ts_r s + 1)^2), biproper.

Plain NumPy only: the Pid2Dof FMU calls this at initialisation and its
resources hold tcpa_fmi, NumPy and SciPy, not python-control (the tests
cross-check against python-control).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tcpa_fmi.bounds import Bound, Checked
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models.antagonistic import A0_VY, A1_VY, B_VY

THESIS_POLES = (complex(-10.5, 10.5) / math.sqrt(2), complex(-10.5, -10.5) / math.sqrt(2), complex(-10.5, 0.0))
"""Desired closed-loop poles of section 4.2.3 [1/s]."""
THESIS_TS_R = 0.01
"""Time constant Ts of the reference model G_r [s] (section 4.2.3)."""


class PolePlacementError(ParameterError):
    """Desired poles that cannot be placed (unstable, not conjugate-closed, wrong count)."""


@dataclass(frozen=True)
class OpenLoopModel(Checked):
    """G_OL = b0 / (s^2 + a1 s + a0) (eq. 45).

    Attributes
    ----------
    b0 : float
        Numerator [%/(V s^2)], != 0.
    a1 : float
        Coefficient of s [1/s].
    a0 : float
        Coefficient of s^0 [1/s^2].
    """

    b0: float = B_VY / 2.0
    a1: float = A1_VY
    a0: float = A0_VY

    bounds = (Bound("b0"), Bound("a1"), Bound("a0"),
              lambda m: ["b0 = 0: the model has no input, the gains divide by b0"] if m.b0 == 0.0 else [])

    @property
    def denominator(self) -> tuple[float, float, float]:
        """s^2 + a1 s + a0, descending powers."""
        return (1.0, self.a1, self.a0)


@dataclass(frozen=True)
class PidGains:
    """Gains of G_PID = Kp + Ki/s + Kd s.

    Attributes
    ----------
    Kp : float
        Proportional gain [V/%].
    Ki : float
        Integral gain [V/(% s)].
    Kd : float
        Derivative gain [V s/%].
    """

    Kp: float
    Ki: float
    Kd: float


def pole_problems(poles: Sequence[complex], tol: float = 1e-9) -> list[str]:
    """Why ``poles`` cannot be the closed-loop poles (empty if they can).

    Three poles, finite, all strictly in the left half plane, and closed under
    complex conjugation (so the PID gains are real).  Each message names the
    poles as p1, p2, p3 with the parameters that set them (the Pid2Dof FMU's and
    the preset's ``p<i>_re``, ``p<i>_im``): "p1 = nan+7.42462j (p1_re, p1_im) must
    be finite".
    """
    poles = [complex(p) for p in poles]
    if len(poles) != 3:
        return [f"poles: {len(poles)} given, a PID on a second-order model places exactly 3"]
    found = [f"{_label(i, p)} must be finite" for i, p in enumerate(poles)
             if not (math.isfinite(p.real) and math.isfinite(p.imag))]
    if found:
        return found
    found = [f"{_label(i, p)} is not in the open left half plane (Re >= 0): the closed loop would be unstable"
             for i, p in enumerate(poles) if p.real >= 0.0]
    remaining = list(range(len(poles)))
    while remaining:
        i = remaining.pop(0)
        p = poles[i]
        if abs(p.imag) <= tol * max(1.0, abs(p)):
            continue
        match = min(range(len(remaining)), key=lambda j: abs(poles[remaining[j]] - p.conjugate()), default=None)
        if match is None or abs(poles[remaining[match]] - p.conjugate()) > tol * max(1.0, abs(p)):
            found.append(f"poles {', '.join(_label(j, q) for j, q in enumerate(poles))} are not closed under "
                         f"complex conjugation: p{i + 1} has no conjugate partner, the gains would not be real")
            break
        remaining.pop(match)
    return found


def _label(index: int, pole: complex) -> str:
    """'p1 = -7.42462+7.42462j (p1_re, p1_im)' for the pole of 0-based ``index``."""
    name = f"p{index + 1}"
    return f"{name} = {pole.real:.6g}{pole.imag:+.6g}j ({name}_re, {name}_im)"


def pid_gains(model: OpenLoopModel, poles: Sequence[complex]) -> PidGains:
    """PID gains placing the closed-loop poles of G_PID G_OL at ``poles`` (eqs. 49-51).

    Parameters
    ----------
    model : OpenLoopModel
    poles : sequence of 3 complex
        Desired closed-loop poles [1/s], Re < 0, conjugate-closed.

    Raises
    ------
    PolePlacementError
        If the poles are unstable, not conjugate-closed or not three, or the model is invalid.
    """
    found = model.problems() + pole_problems(poles)
    if found:
        raise PolePlacementError(found)
    p1, p2, p3 = (complex(p) for p in poles)
    kp = ((p1 * p2 + p2 * p3 + p1 * p3).real - model.a0) / model.b0
    kd = (-(p1 + p2 + p3).real - model.a1) / model.b0
    ki = -(p1 * p2 * p3).real / model.b0
    return PidGains(Kp=kp, Ki=ki, Kd=kd)


def closed_loop_polynomial(model: OpenLoopModel, gains: PidGains, Tf: float = 0.0) -> np.ndarray:
    """Characteristic polynomial of the loop G_PID G_OL, descending powers of s.

    Parameters
    ----------
    model : OpenLoopModel
    gains : PidGains
    Tf : float
        Time constant [s] of the derivative filter Kd s / (Tf s + 1); 0 for the ideal PID of eq. 48.

    Returns
    -------
    numpy.ndarray
        Monic coefficients (degree 3 for Tf = 0, else 4).
    """
    den = np.array(model.denominator)
    # C = (Kd s^2 + Kp s + Ki)/s for Tf = 0; with the filter
    # C = ((Kp Tf + Kd) s^2 + (Kp + Ki Tf) s + Ki) / (s (Tf s + 1)).
    c_num = np.array([gains.Kp * Tf + gains.Kd, gains.Kp + gains.Ki * Tf, gains.Ki])
    c_den = np.polymul([1.0, 0.0], [Tf, 1.0]) if Tf > 0 else np.array([1.0, 0.0])
    char = np.polyadd(np.polymul(c_den, den), model.b0 * c_num)
    return char / char[0]


def closed_loop_problems(model: OpenLoopModel, gains: PidGains, poles: Sequence[complex],
                         rtol: float = 1e-9) -> list[str]:
    """Check that the ideal-PID closed loop has exactly ``poles`` as roots (empty list if so).

    The characteristic polynomial is compared coefficient by coefficient with
    prod (s - p_i), relative to the largest coefficient.
    """
    char = closed_loop_polynomial(model, gains)
    want = np.real(np.poly(np.array(poles, dtype=complex)))
    scale = max(1.0, float(np.max(np.abs(want))))
    diff = np.abs(char - want) / scale
    return [f"coefficient of s^{len(want) - 1 - i}: {char[i]:.9g} != {want[i]:.9g}"
            for i in np.flatnonzero(diff > rtol)]


def reference_model(Ts_r: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """G_r = 1/(Ts_r s + 1)^2 (eq. 44) as (numerator, denominator), ``Ts_r`` [s] > 0."""
    if not (math.isfinite(Ts_r) and Ts_r > 0):
        raise PolePlacementError([f"Ts_r = {float(Ts_r)} must be > 0"])
    return (1.0,), (Ts_r * Ts_r, 2.0 * Ts_r, 1.0)


def feedforward(model: OpenLoopModel, Ts_r: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """G_FF = G_OL^-1 G_r = (s^2 + a1 s + a0) / (b0 (Ts_r s + 1)^2) (eq. 46), biproper.

    Returns
    -------
    (numerator, denominator), descending powers of s, from r [%] to u_FF [V].
    """
    found = model.problems()
    if found:
        raise PolePlacementError(found)
    _, gr_den = reference_model(Ts_r)
    return model.denominator, tuple(model.b0 * c for c in gr_den)
