"""Q-filter time constant of the disturbance observer (thesis 3.3.2, eq. 30; SPEC 2.2).

Q(s) = 1/(Tc s + 1).  Two limits bound Tc from below:

- the sample time: Q must be slow against the controller's sampling, the ZOH
  discretisation of Q G^-1 otherwise acts on single-sample noise; the thesis's
  Tc = 0.1 s is 100 Ts at Ts = 1 ms, and ``SAMPLES_PER_TC = 100`` keeps that ratio;
- the measurement noise: Q G^-1 = (s + a)/(b (Tc s + 1)) passes noise at high
  frequency with the gain 1/(b Tc) into d_hat and so into u; keeping that
  noise within ``noise_fraction`` (1 %) of u_max needs
  Tc >= sigma / (b noise_fraction u_max).

Tc is the larger of the two.  A larger Tc makes the observer slower to reject a
disturbance: it should stay below the closed loop's own time constant (checked
by the verification, not here).  Plain NumPy-free arithmetic.
"""

from __future__ import annotations

import math

from tcpa_fmi.errors import ParameterError

SAMPLES_PER_TC = 100
"""Tc >= SAMPLES_PER_TC Ts; with Ts = 1 ms the thesis's Tc = 0.1 s."""


def q_filter_time_constant(b: float, Ts: float, noise_sigma: float = 0.0, u_max: float = 100.0,
                           noise_fraction: float = 0.01) -> tuple[float, str]:
    """Tc [s] and the reason, for the nominal model b/(s + a) (see the module docstring).

    Parameters
    ----------
    b : float
        Numerator of the nominal model [%/(V^2 s)], != 0.
    Ts : float
        Controller sample time [s], > 0.
    noise_sigma : float
        Standard deviation of the measured y [%] (0: noise-free).
    u_max : float
        Upper saturation limit [V^2].
    noise_fraction : float
        Allowed noise in u as a fraction of u_max.
    """
    if not (math.isfinite(Ts) and Ts > 0):
        raise ParameterError([f"Ts = {Ts!r} s must be > 0"])
    if not (math.isfinite(b) and b != 0):
        raise ParameterError([f"b = {b!r}: the nominal model has no input"])
    by_samples = SAMPLES_PER_TC * Ts
    by_noise = noise_sigma / (abs(b) * noise_fraction * u_max) if noise_sigma > 0 else 0.0
    if by_noise > by_samples:
        return by_noise, (f"noise: sigma = {noise_sigma:g} % through 1/(b Tc) within {100 * noise_fraction:g} % of "
                          f"u_max = {u_max:g} V^2 (the sample-time rule gives {by_samples:g} s)")
    reason = f"{SAMPLES_PER_TC} Ts = {by_samples:g} s (thesis 0.1 s at 1 ms)"
    if noise_sigma > 0:
        reason += f"; the noise sigma = {noise_sigma:g} % needs only {by_noise:.3g} s"
    return by_samples, reason
