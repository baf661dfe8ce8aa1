"""Direct continuous-time identification of G(s) by SRIVC (simplified refined instrumental variable).

This is the fallback of :func:`tcpa_fmi.identification.n4sid.identify` when the
N4SID estimate has no continuous ZOH equivalent (a discrete pole on the
negative real axis or at zero, typically a weakly excited fast mode that the
noise pushed across; see :func:`~tcpa_fmi.identification.n4sid.d2c_zoh`), and
the first stage of its output-error refinement
(:func:`~tcpa_fmi.identification.n4sid.refine`).
SRIVC estimates the coefficients a0..a_{n-1}, b0..b_m of

    A(s) y = B(s) u,   A(s) = s^n + a_{n-1} s^{n-1} + ... + a0,   B(s) = b_m s^m + ... + b0,

directly in continuous time, so no discrete-to-continuous conversion is needed
(Young & Jakeman 1980; Garnier, Gilson & Young 2008, the CONTSID toolbox's
``srivc``; it is the output-error special case of Young's RIVC).

Each iteration k takes the current estimate (A_k, B_k) and

1. prefilters u and y with s^i / A_k(s), i = 0..n (state-variable filters: the
   derivatives the regression needs, without differentiating noisy data);
2. simulates the noise-free model output x = B_k / A_k [u] and prefilters it
   the same way: those are the instruments, uncorrelated with the noise;
3. solves the instrumental-variable normal equations of
   y_f^(n) = -a_{n-1} y_f^(n-1) - ... - a0 y_f + b_m u_f^(m) + ... + b0 u_f
   for the new (A_{k+1}, B_{k+1}), reflecting any unstable pole.

The first iteration uses the regressors themselves as instruments (the
least-squares state-variable-filter estimate).  With white measurement noise the
fixed point is the output-error (maximum-likelihood) estimate, asymptotically:
it is what :func:`~tcpa_fmi.identification.n4sid.refine` would converge to, and
it is reached in a few tens of cheap linear steps from almost any stable start.

Filtering is exact where the data allow it: u is held over each sample (ZOH),
so its prefiltered values are computed exactly; y is a sampled continuous
signal, prefiltered assuming it is linear between samples (first-order hold,
error O(dt^2)).  The prefilter is split into first-order modes
sum_j r_j / (s - p_j), each one well-conditioned recursion (as
:func:`tcpa_fmi.identification.fit.simulate_u` does), with repeated poles
nudged apart (the prefilter need only be close to A_k: the IV equation holds for
any stable prefilter).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy import signal

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.models.hammerstein import HammersteinParams

logger = logging.getLogger(__name__)

#: Relative change of the model output between iterations below which SRIVC has converged.
#: (The output, not the coefficients: weakly excited fast poles may drift along a
#: flat valley of the fit long after the output, and so the fit, has settled.)
TOLERANCE = 1e-6
#: Iterations after which SRIVC stops and keeps its last estimate (with a warning).
MAX_ITERATIONS = 60
#: Smallest distance between prefilter poles, relative to the largest pole.
POLE_SEPARATION = 1e-4


class SrivcError(TcpaFmiError, ArithmeticError):
    """SRIVC broke down numerically (singular normal equations or non-finite coefficients)."""

    exit_code = EXIT_FAILED


@dataclass(frozen=True)
class SrivcResult:
    """Result of :func:`srivc`.

    Attributes
    ----------
    params : HammersteinParams
        Estimated G(s) (y0 = 0).
    iterations : int
        Iterations done.
    converged : bool
        Whether the relative change of the model output fell below :data:`TOLERANCE`.
    """

    params: HammersteinParams
    iterations: int
    converged: bool


def _separated(poles: np.ndarray) -> np.ndarray:
    """``poles`` with (nearly) repeated ones moved apart by :data:`POLE_SEPARATION` (relative)."""
    scale = np.max(np.abs(poles))
    gaps = np.abs(poles[:, None] - poles[None, :]) + np.diag(np.full(len(poles), np.inf))
    if np.min(gaps) >= POLE_SEPARATION * scale:
        return poles
    # Close poles are a real pair or a conjugate pair with a tiny imaginary part:
    # real parts spread by factors 1, 1 + 2 eps, 1 + 4 eps are distinct and still close.
    return np.sort(poles.real) * (1.0 + 2.0 * POLE_SEPARATION * np.arange(len(poles)))


def stable_poles(poles) -> np.ndarray:
    """Poles with the real part of unstable or marginal ones reflected into the left half-plane [1/s]."""
    poles = np.asarray(poles, dtype=complex)
    scale = max(float(np.max(np.abs(poles))), 1e-12)
    real = np.where(poles.real >= 0.0, -np.abs(poles.real) - 1e-6 * scale, poles.real)
    return real + 1j * poles.imag


def _mode(p: complex, x: np.ndarray, dt: float, hold: str) -> np.ndarray:
    """Samples of 1/(s - p) [x] at rest at the start, x held (``"zoh"``) or linear (``"foh"``) between samples."""
    e = np.exp(p * dt)
    g = np.expm1(p * dt) / p  # integral of exp(p (dt - tau)) over one step
    data = x.astype(complex) if p.imag != 0.0 else x
    if hold == "zoh":
        return signal.lfilter([0.0, g], [1.0, -e], data)
    late = (e - 1.0 - p * dt) / (p * p * dt)  # weight of x[k+1]; x[k] gets g - late
    return signal.lfilter([late, g - late], [1.0, -e], data)


def prefiltered(denominator, x: np.ndarray, dt: float, hold: str) -> np.ndarray:
    """Rows s^0 / A [x], s^1 / A [x], ..., s^n / A [x] for a monic stable A of degree n.

    Parameters
    ----------
    denominator : array_like
        A(s), descending powers, monic [1/s^k].
    x : numpy.ndarray
        Samples at the uniform step ``dt`` [s], the signal at rest before the first.
    dt : float
        Sample time [s].
    hold : {"zoh", "foh"}
        Intersample behaviour of x: held (exact for a ZOH input) or linear.

    Returns
    -------
    numpy.ndarray
        Shape (n + 1, len(x)).
    """
    denominator = np.asarray(denominator, dtype=float)
    n = len(denominator) - 1
    poles = _separated(np.roots(denominator))
    derivative = np.polyder(np.real(np.poly(poles)))
    rows, weights = [], []  # real rows (Re m, Im m per complex mode) and their weights per power of s
    done = set()
    for j, p in enumerate(poles):
        if j in done:
            continue
        residue = 1.0 / np.polyval(derivative, p)
        powers = residue * p ** np.arange(n + 1)
        if p.imag != 0.0:  # a conjugate pair: twice the real part of one mode
            done.add(int(np.argmin(np.abs(poles - np.conj(p)))))
            mode = _mode(p, x, dt, hold)
            rows += [mode.real, mode.imag]
            weights += [2.0 * powers.real, -2.0 * powers.imag]
        else:
            rows.append(np.real(_mode(p.real, x, dt, hold)))
            weights.append(powers.real)
    out = np.column_stack(weights) @ np.vstack(rows)
    out[n] += x  # s^n / A = 1 + sum r p^n / (s - p)
    return out


def _params(order: int, a: np.ndarray, b: np.ndarray) -> HammersteinParams:
    """HammersteinParams from A(s) (descending, monic) and B(s) (descending, degree m)."""
    a_asc = [float(c) for c in a[::-1][:order]] + [0.0] * (3 - order)
    b_asc = [float(c) for c in b[::-1]] + [0.0] * (3 - len(b))
    return HammersteinParams(order=order, a0=a_asc[0], a1=a_asc[1], a2=a_asc[2],
                             b0=b_asc[0], b1=b_asc[1], b2=b_asc[2], y0=0.0)


def srivc(u, y, dt: float, start_poles, numerator_degree: int | None = None) -> SrivcResult:
    """SRIVC estimate of G(s) = B(s) / A(s) from a ZOH input and a sampled output.

    Parameters
    ----------
    u : array_like
        Input held over each sample, here u = v^2 [V^2]; the system is at rest at the first sample.
    y : array_like
        Measured output [%] at the same sample times.
    dt : float
        Sample time [s].
    start_poles : array_like
        Poles of the starting A(s) [1/s], n = len(start_poles) = order 1..3,
        complex ones in conjugate pairs.  Unstable ones are reflected.  The
        result depends little on them (see the module docstring).
    numerator_degree : int, optional
        Degree m of B(s), 0..n-1 (default n-1).

    Returns
    -------
    SrivcResult

    Raises
    ------
    SrivcError
        If the normal equations are singular or the coefficients not finite.
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    order = len(start_poles)
    if not 1 <= order <= 3:
        raise ValueError(f"{order} start poles: the order must be 1..3")
    m = order - 1 if numerator_degree is None else numerator_degree
    if not 0 <= m < order:
        raise ValueError(f"numerator_degree = {numerator_degree} must be in 0..{order - 1}")
    a = np.real(np.poly(stable_poles(start_poles)))
    b = None
    converged = False
    change = np.inf
    previous = None
    iteration = 0
    while iteration < MAX_ITERATIONS:
        uf = prefiltered(a, u, dt, "zoh")
        inputs = uf[m::-1]  # rows for b_m..b0
        x = None if b is None else b @ inputs  # noise-free output of the current model, B_k / A_k [u]
        if x is not None and previous is not None:
            change = float(np.linalg.norm(x - previous) / (np.linalg.norm(x) or 1.0))
            if change < TOLERANCE:
                converged = True
                break
        previous = x
        iteration += 1
        yf = prefiltered(a, y, dt, "foh")
        phi = np.vstack([-yf[order - 1 :: -1][:order], inputs])  # rows for a_{n-1}..a0, b_m..b0
        if x is None:
            zeta = phi  # first step: least squares (state-variable filter estimate)
        else:
            zeta = np.vstack([-prefiltered(a, x, dt, "foh")[order - 1 :: -1][:order], inputs])
        scale = np.linalg.norm(phi, axis=1)
        scale[scale == 0.0] = 1.0
        zeta, phi = zeta / scale[:, None], phi / scale[:, None]
        try:
            theta = np.linalg.solve(zeta @ phi.T, zeta @ yf[order]) / scale
        except np.linalg.LinAlgError as exc:
            raise SrivcError(f"iteration {iteration}: singular instrumental-variable equations") from exc
        if not np.all(np.isfinite(theta)):
            raise SrivcError(f"iteration {iteration}: non-finite coefficients")
        a = np.real(np.poly(stable_poles(np.roots(np.concatenate([[1.0], theta[:order]])))))
        b = theta[order:]
    params = _params(order, a, b)
    if not converged:
        logger.warning("SRIVC did not converge in %d iterations (last relative change %.3g); keeping the last "
                       "estimate", MAX_ITERATIONS, change)
    logger.debug("SRIVC: %d iterations, poles %s", iteration, np.roots(params.denominator))
    return SrivcResult(params=params, iterations=iteration, converged=converged)
