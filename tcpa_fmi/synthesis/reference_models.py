"""Poles and time constants from time-domain targets (IMC lambda, 2-DOF PID poles).

- IMC (thesis 3.4, SPEC 2.3): F = 1/(lambda s + 1)^n has the 10-90 % rise time
  c_n lambda, c_n the difference of the gamma-CDF quantiles (4.22 for n = 3,
  ln 9 = 2.197 for n = 1), so lambda = t_r / c_n.  The factor is computed by
  :func:`tcpa_fmi.synthesis.imc.rise_time_factor`.
- 2-DOF PID (thesis 4.2.3): three poles from a bandwidth wn [rad/s] and
  damping zeta: the pair wn (-zeta +/- j sqrt(1 - zeta^2)) and the real pole
  -wn.  The thesis's (-10.5 +/- 10.5i)/sqrt(2), -10.5 are wn = 10.5 rad/s,
  zeta = 1/sqrt(2).
"""

from __future__ import annotations

import math

from tcpa_fmi.synthesis.imc import rise_time_factor
from tcpa_fmi.errors import ParameterError


def imc_lambda(rise_time: float, n: int) -> float:
    """lambda [s] of F = 1/(lambda s + 1)^n whose 10-90 % rise time is ``rise_time`` [s]."""
    if not (math.isfinite(rise_time) and rise_time > 0):
        raise ParameterError([f"rise_time = {rise_time!r} s must be > 0"])
    return rise_time / rise_time_factor(n)


def pid_poles(bandwidth: float, damping: float) -> tuple[complex, complex, complex]:
    """Closed-loop poles [1/s] wn (-zeta +/- j sqrt(1 - zeta^2)) and -wn, for ``bandwidth`` wn [rad/s]."""
    found = []
    if not (math.isfinite(bandwidth) and bandwidth > 0):
        found.append(f"bandwidth = {bandwidth!r} rad/s must be > 0")
    if not (math.isfinite(damping) and 0 < damping <= 1):
        found.append(f"damping = {damping!r} must lie in (0, 1]")
    if found:
        raise ParameterError(found)
    wd = bandwidth * math.sqrt(1.0 - damping * damping)
    sigma = bandwidth * damping
    return complex(-sigma, wd), complex(-sigma, -wd), complex(-bandwidth, 0.0)
