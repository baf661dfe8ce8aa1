"""ForeignPlant's responses in closed form (partial fractions of G), independent of its C and of tcpa-fmi.

``G(s) = gain / (s^3 + c2 s^2 + c1 s + c0)`` has simple poles ``p_k`` (the ch3_2 fit: -0.3745 and
-46.06 +/- 10.62j), so its unit step response is ``gain/c0 + sum_k gain / (p_k den'(p_k)) e^(p_k t)``, and the
response to a voltage held piecewise constant is the sum of the steps of ``voltage^2``.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from tests.fmus.foreign.build import C0, C1, C2, GAIN

DENOMINATOR = np.array([1.0, C2, C1, C0])


def unit_step(t, gain: float = GAIN, denominator=DENOMINATOR) -> np.ndarray:
    """Response of G to a unit step of its input at t = 0, at the times ``t`` [s] (0 before)."""
    t = np.asarray(t, dtype=float)
    poles = np.roots(denominator)
    slope = np.polyder(denominator)
    y = np.full(t.shape, gain / denominator[-1], dtype=complex)
    for pole in poles:
        y = y + gain / (pole * np.polyval(slope, pole)) * np.exp(pole * np.clip(t, 0.0, None))
    return np.where(t >= 0.0, y.real, 0.0)


def held_response(t, switch_times, voltages) -> np.ndarray:
    """``position(t)`` [%] from rest for ``voltage = voltages[k]`` [V] from ``switch_times[k]`` [s] on (0 before)."""
    t = np.asarray(t, dtype=float)
    y = np.zeros_like(t)
    previous = 0.0
    for start, voltage in zip(switch_times, voltages):
        y = y + (voltage ** 2 - previous) * unit_step(t - start)
        previous = voltage ** 2
    return y


def crossing_time(level: float, voltage: float, start: float = 0.0) -> float:
    """When ``position`` first reaches ``level`` [%] for ``voltage`` [V] applied from ``start`` [s] (monotone rise)."""
    steady = voltage ** 2 * GAIN / C0
    if not level < steady:
        raise ValueError(f"level {level} % is not below the steady state {steady} %")
    return start + brentq(lambda s: voltage ** 2 * float(unit_step(np.array([s]))[0]) - level, 0.0, 1e3, xtol=1e-14)
