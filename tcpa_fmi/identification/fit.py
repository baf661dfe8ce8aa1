"""Fit ratio and simulation of an identified Hammerstein model on a voltage record.

The fit ratio is the normalised-root-mean-square-error fit that MATLAB's
``compare`` reports (SPEC 3, metric definitions):

    fit = 100 (1 - ||y - y_hat|| / ||y - mean(y)||)   [%],

100 % for a perfect model, 0 % for one no better than the mean, negative for
worse.  The model is simulated exactly as the plant FMU steps it: u = v^2 held
over each sample (ZOH), G(s) discretised by :func:`tcpa_fmi.models.lti.zoh_discretize`,
y[k] = C x[k] (strictly proper, so y[k] depends on v[0..k-1] only).  The
stepping is done with :func:`scipy.signal.lfilter` on the discrete transfer
modes of the same ZOH model (see :func:`simulate_u`), which is the same numbers
(to rounding) and thousands of times faster than a Python loop over a long record.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from tcpa_fmi.models.hammerstein import HammersteinParams, discretize
from tcpa_fmi.models.lti import DiscreteStateSpace


def fit_ratio(y, y_hat) -> float:
    """NRMSE fit ratio of ``y_hat`` to ``y`` [%].

    Parameters
    ----------
    y : array_like
        Measured output [%].
    y_hat : array_like
        Model output [%], same length.

    Returns
    -------
    float
        100 (1 - ||y - y_hat|| / ||y - mean(y)||).

    Raises
    ------
    ValueError
        If the lengths differ, the arrays are empty, or ``y`` is constant.
    """
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.shape != y_hat.shape or y.ndim != 1 or y.size == 0:
        raise ValueError(f"y and y_hat must be 1-D of equal length, got shapes {y.shape} and {y_hat.shape}")
    spread = np.linalg.norm(y - y.mean())
    if spread == 0.0:
        raise ValueError("y is constant: the fit ratio is undefined")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / spread))


def discrete_filter(system: DiscreteStateSpace) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator in z^-1 of a discrete state-space system (for lfilter)."""
    num, den = signal.ss2tf(np.array(system.a), np.array(system.b)[:, None],
                            np.array(system.c)[None, :], [[system.d]])
    return num[0], den


def _modal_response(params: HammersteinParams, dt: float, u: np.ndarray) -> np.ndarray | None:
    """ZOH response as a sum of first-order modes, or None if poles (nearly) repeat.

    G(s) = sum r_i / (s - p_i) has the exact ZOH equivalent
    sum r_i (exp(p_i dt) - 1) / p_i / (z - exp(p_i dt)).  Each mode is a
    well-conditioned first-order recursion, whereas the expanded z-polynomial of a
    3rd-order model at 1 ms has its roots within 4e-4 of 1 and loses ~6 digits,
    too many for the finite differences of the output-error refinement.
    """
    residues, poles, _ = signal.residue(params.numerator, params.denominator)
    if len(poles) != params.order or np.any(poles == 0.0):
        return None
    gaps = np.abs(poles[:, None] - poles[None, :]) + np.diag(np.full(len(poles), np.inf))
    if np.min(gaps) < 1e-6 * np.max(np.abs(poles)):
        return None
    y = np.zeros(len(u))
    done = set()
    for i, (r, p) in enumerate(zip(residues, poles)):
        if i in done:
            continue
        z = np.exp(p * dt)
        mode = signal.lfilter([0.0, r * np.expm1(p * dt) / p], [1.0, -z], u.astype(complex if p.imag else float))
        if p.imag != 0.0:  # a complex pair contributes twice the real part of one mode
            partner = int(np.argmin(np.abs(poles - np.conj(p))))
            done.add(partner)
            y += 2.0 * mode.real
        else:
            y += np.real(mode)
    return y


def _response(params: HammersteinParams, dt: float, u: np.ndarray) -> np.ndarray:
    y = _modal_response(params, dt, u)
    if y is None:  # repeated poles: expanded transfer function of the zoh_discretize realisation
        num, den = discrete_filter(discretize(params, dt))
        y = signal.lfilter(num, den, u)
    return y


def simulate_u(params: HammersteinParams, dt: float, u) -> np.ndarray:
    """Output [%] of G(s) for a squared-voltage record ``u`` [V^2] held over steps of ``dt`` [s].

    Exact ZOH: the same numbers as stepping :func:`tcpa_fmi.models.hammerstein.discretize`
    sample by sample (to rounding), computed mode by mode (see :func:`_modal_response`).
    The model starts at rest at the equilibrium producing ``params.y0``:
    by linearity y = y0 + G[u - u0] with u0 = y0 / G(0).
    """
    params = params.validated()
    u = np.asarray(u, dtype=float)
    if params.y0 == 0.0:
        return _response(params, dt, u)
    u0 = params.y0 / params.dc_gain
    return params.y0 + _response(params, dt, u - u0)


def simulate(params: HammersteinParams, time, v) -> np.ndarray:
    """Output [%] of the Hammerstein model for a voltage record, u = v^2 (ZOH).

    Parameters
    ----------
    params : HammersteinParams
        Identified or preset model.
    time : array_like
        Uniform sample times [s].
    v : array_like
        Voltage [V] at those times, held until the next sample.

    Returns
    -------
    numpy.ndarray
        y [%] at the sample times.
    """
    time = np.asarray(time, dtype=float)
    v = np.asarray(v, dtype=float)
    if time.shape != v.shape or time.size < 2:
        raise ValueError(f"time and v must be 1-D of equal length >= 2, got {time.shape} and {v.shape}")
    dt = float((time[-1] - time[0]) / (time.size - 1))
    return simulate_u(params, dt, v * v)


def model_fit(params: HammersteinParams, time, v, y) -> float:
    """Fit ratio [%] of ``params`` simulated on (time, v) against the measured ``y``."""
    return fit_ratio(y, simulate(params, time, v))
