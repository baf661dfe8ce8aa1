"""Subspace identification (N4SID) of the Hammerstein model's G(s) from u = v^2 to y.

The thesis (sections 3.3.2, 3.4.2) identified a discrete-time state-space
model with MATLAB's ``n4sid`` and converted it to continuous time assuming a
zero-order hold.  This module does the same, in steps 1-3 below, refines
the result (step 4) and falls back to a direct continuous-time estimate (step 5):

1. **Subspace step (A, C).**  Block Hankel matrices of past/future inputs and
   outputs (``block_rows`` = i block rows each), the LQ decomposition of
   [U_f; W_p; Y_f] with W_p = [U_p; Y_p], and the SVD of the part of the future
   outputs that the past data W_p explains once the future inputs U_f are
   projected out: that is the N4SID oblique projection Y_f /_{U_f} W_p with the
   MOESP weighting W_1 = I, W_2 = Pi_{U_f^perp} (Van Overschee & De Moor,
   *Subspace Identification for Linear Systems*, 1996, Theorem 2 and sec. 4.3.1;
   it is also PO-MOESP, Verhaegen 1994).  The past outputs act as
   instruments, so white measurement noise does not bias the estimate.  The
   n leading left singular vectors span the extended observability matrix
   Gamma_i; C is its first row and A solves the shift equation
   Gamma_i[1:] = Gamma_i[:-1] A in least squares.
2. **B with D = 0.**  G is strictly proper (SPEC 1.1), so D = 0; with A, C
   fixed the output is linear in B, y = sum_q B_q y_q, where y_q is the response of
   (A, e_q, C) to u.  B is the least-squares solution over the whole record,
   which minimises the simulation error (the quantity the fit ratio measures).
   The record must start at rest (a pulse response of an unheated actuator).
3. **ZOH to continuous time.**  The matrix logarithm of the augmented
   ZOH matrix, logm([[A, B], [0, 1]]) / dt = [[A_c, B_c], [0, 0]]
   (:func:`scipy.linalg.logm`), the exact inverse of the ZOH discretisation;
   then the transfer function.  python-control 0.10 has no ``d2c``.

4. **Output-error refinement** (:func:`refine`, default on): minimum of the
   simulation error of the full-rate record, started from step 3, reached by
   SRIVC iterations (step 5's method) and a Levenberg-Marquardt polish.  For
   ``ch3_2`` with 0.01 % noise the N4SID mechanical pair is 5-60 % off (it moves
   y by only ~0.02 %): subspace estimates are consistent but not efficient.
   With ``numerator_degree=0`` (the thesis's b0 / (s^n + ...)) the refined poles
   come within 2 %; ``refine_output_error=False`` gives the plain N4SID model.

5. **Fallback: SRIVC** (:mod:`tcpa_fmi.identification.srivc`).  When step 3 has
   no answer (a discrete pole on the closed negative real axis: a weakly excited
   fast mode that the noise pushed across, e.g. 0.9975, 0.8239, -0.8285 at
   10 ms for a thermal pole at -0.25 1/s, a mechanical pair at -25 +/- 10j 1/s
   and 0.01 % sensor noise on 160 s of 1 kHz pulses; the order-3 test case in
   ``tests/tcpa_fmi/test_identification_matrix.py``) or the continuous model
   is unstable, G(s) is estimated directly in continuous time by the refined
   instrumental-variable method SRIVC, started from the N4SID poles that do
   map (the others replaced by a fast real pole), then refined as in step 4.  :attr:`Identification.method` says which path
   was taken and :attr:`Identification.n4sid_problem` why.  Another
   ``decimation`` (CLI ``--decimate``) may also give N4SID a valid model.

Why this is implemented here rather than taken from PyPI: python-control has
no N4SID; ``nfoursid`` (maintained) always estimates a feedthrough D, wants
pandas data frames and a Kalman noise model; ``sippy-unipi`` pulls in casadi
and sympy.  Neither enforces D = 0, and both would be new dependencies for a
~100-line algorithm that is tested here against known systems.

**Decimation.**  The record (1 ms) is decimated by ``decimation`` (default 10,
i.e. 10 ms) before the subspace step: with 1 ms the thermal pole of ``ch3_2``
(-0.3745 1/s) sits at z = 0.99963, so close to 1 that the shift equation is
ill-conditioned and a Hankel horizon of tens of rows covers a few hundredths
of its time constant.  At 10 ms it is at z = 0.9963 and the fastest model
dynamics in the thesis (the mechanical pair of ``ch3_2``, |s| = 47 rad/s,
7.5 Hz) is still at |z| = 0.63, well inside the 50 Hz Nyquist band.  Each
decimated input sample is the mean of u over its block (exact for an input
piecewise constant on the blocks, as the pulses are) and each output sample
is y at the block start, so the decimated data obeys the 10 ms ZOH model.
The fit ratio is computed on the original 1 ms record.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, signal

from tcpa_fmi.identification.data import IdentificationDataError, PulseResponse, check_length
from tcpa_fmi.identification.errors import IdentificationError
from tcpa_fmi.identification.fit import model_fit, simulate_u
from tcpa_fmi.identification.srivc import SrivcError, srivc
from tcpa_fmi.models.hammerstein import HammersteinParams

logger = logging.getLogger(__name__)

#: Default decimation of 1 ms records (10 ms identification sample time, see module docstring).
DEFAULT_DECIMATION = 10
#: Default number of block rows i: several times the largest order (3) and a
#: horizon of i * 10 ms = 0.2 s, several mechanical time constants of ch3_2.
DEFAULT_BLOCK_ROWS = 20


#: Values of :attr:`Identification.method`.
METHOD_N4SID = "N4SID + ZOH d2c"
METHOD_N4SID_REFINED = "N4SID + ZOH d2c + output-error refinement"
METHOD_SRIVC = "SRIVC (direct continuous-time)"
METHOD_SRIVC_REFINED = "SRIVC + output-error refinement"


class NoZohEquivalentError(IdentificationError):
    """A discrete model has no real continuous-time ZOH equivalent (pole on the closed negative real axis)."""


def plain_numbers(values, digits: int = 4) -> str:
    """``values`` as comma-separated plain numbers for messages, e.g. ``0.9975, -46.06+10.62j``."""
    parts = []
    for x in np.atleast_1d(np.asarray(values)):
        x = complex(x)
        if x.imag == 0.0:
            parts.append(f"{x.real:.{digits}g}")
        else:
            parts.append(f"{x.real:.{digits}g}{x.imag:+.{digits}g}j")
    return ", ".join(parts)


@dataclass(frozen=True)
class DiscreteModel:
    """x[k+1] = A x[k] + B u[k], y[k] = C x[k] (D = 0), sample time ``dt`` [s]."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    dt: float
    singular_values: np.ndarray


@dataclass(frozen=True)
class Identification:
    """Result of :func:`identify`.

    Attributes
    ----------
    params : HammersteinParams
        Identified G(s) (y0 = 0).
    fit_pct : float
        Fit ratio [%] of ``params`` on the full-rate record.
    discrete : DiscreteModel
        The discrete-time model at the identification sample time.
    source : str
        Record the model was identified from.
    n4sid_params : HammersteinParams or None
        The N4SID + ZOH model before the output-error refinement; None if it
        had no valid continuous equivalent (then ``n4sid_problem`` says why).
    method : str
        The path taken, one of :data:`METHOD_N4SID`, :data:`METHOD_N4SID_REFINED`,
        :data:`METHOD_SRIVC`, :data:`METHOD_SRIVC_REFINED`.
    n4sid_problem : str or None
        Why the N4SID model was not used (None if it was).
    decimation : int
        Decimation of the record for the subspace step.
    """

    params: HammersteinParams
    fit_pct: float
    discrete: DiscreteModel
    source: str
    n4sid_params: HammersteinParams | None
    method: str = METHOD_N4SID_REFINED
    n4sid_problem: str | None = None
    decimation: int = DEFAULT_DECIMATION

    @property
    def poles(self) -> np.ndarray:
        """Continuous poles of G(s) [1/s]."""
        return np.roots(self.params.denominator)


def block_hankel(x: np.ndarray, rows: int, columns: int, start: int = 0) -> np.ndarray:
    """Hankel matrix H[r, c] = x[start + r + c] of a scalar signal."""
    return np.lib.stride_tricks.sliding_window_view(x[start : start + rows + columns - 1], columns)[:rows]


def decimate_record(u: np.ndarray, y: np.ndarray, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """Block-mean input and block-start output for a ZOH model at ``factor`` times the sample time."""
    n = (len(u) // factor) * factor
    return u[:n].reshape(-1, factor).mean(axis=1), y[:n:factor].copy()


def subspace_ac(u: np.ndarray, y: np.ndarray, order: int, block_rows: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, C of order ``order`` from scalar input/output data (step 1 of the module docstring).

    Returns
    -------
    a, c : numpy.ndarray
        State matrix (order x order) and output row (1 x order).
    singular_values : numpy.ndarray
        All singular values of the weighted projection, largest first (an order test).
    """
    i = block_rows
    j = len(u) - 2 * i + 1
    # Scaling does not change A; it only balances the LQ decomposition.
    u = u / (np.std(u) or 1.0)
    y = y / (np.std(y) or 1.0)
    up, uf = block_hankel(u, i, j), block_hankel(u, i, j, i)
    yp, yf = block_hankel(y, i, j), block_hankel(y, i, j, i)
    stacked = np.vstack([uf, up, yp, yf]) / np.sqrt(j)
    r = linalg.qr(stacked.T, mode="r")[0]
    lower = r[: 4 * i].T  # L of the LQ decomposition
    l32 = lower[3 * i :, i : 3 * i]
    left, sv, _ = linalg.svd(l32)
    gamma = left[:, :order] * np.sqrt(sv[:order])
    a = linalg.lstsq(gamma[:-1], gamma[1:])[0]
    c = gamma[:1, :]
    return a, c, sv


def least_squares_b(a: np.ndarray, c: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """B minimising ||y - y_hat(B)|| with D = 0 and zero initial state (step 2)."""
    n = a.shape[0]
    columns = []
    for q in range(n):
        e = np.zeros((n, 1))
        e[q, 0] = 1.0
        num, den = signal.ss2tf(a, e, c, [[0.0]])
        columns.append(signal.lfilter(num[0], den, u))
    return linalg.lstsq(np.column_stack(columns), y)[0][:, None]


def d2c_zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Continuous (A_c, B_c) whose ZOH discretisation at ``dt`` [s] is (A, B) (step 3).

    Raises
    ------
    NoZohEquivalentError
        If A has an eigenvalue on the closed negative real axis (no real
        continuous equivalent exists) or the matrix logarithm is complex.
    """
    eig = linalg.eigvals(a)
    if np.any((np.abs(eig.imag) < 1e-12 * np.maximum(1.0, np.abs(eig))) & (eig.real <= 0.0)):
        raise NoZohEquivalentError(
            f"discrete pole(s) {plain_numbers(eig)} at dt = {float(dt):g} s: one is on the closed negative "
            "real axis, so there is no continuous ZOH equivalent"
        )
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n:] = a, b
    aug[n, n] = 1.0
    log = linalg.logm(aug) / dt
    if np.iscomplexobj(log):
        if np.max(np.abs(log.imag)) > 1e-8 * max(1.0, np.max(np.abs(log.real))):
            raise NoZohEquivalentError("the matrix logarithm is complex: no real continuous ZOH equivalent")
        log = log.real
    return log[:n, :n], log[:n, n:]


def n4sid(u, y, order: int, dt: float, block_rows: int = DEFAULT_BLOCK_ROWS) -> DiscreteModel:
    """Discrete-time N4SID (MOESP weighting) with D = 0.

    Parameters
    ----------
    u : array_like
        Input samples (held over each step).
    y : array_like
        Output samples; the system is at rest at the first sample.
    order : int
        State dimension n >= 1, < ``block_rows``.
    dt : float
        Sample time [s].
    block_rows : int
        Number i of block rows of the past and future Hankel matrices.

    Returns
    -------
    DiscreteModel
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    if not 1 <= order < block_rows:
        raise ValueError(f"order = {order} must be >= 1 and < block_rows = {block_rows}")
    if len(u) - 2 * block_rows + 1 < 4 * block_rows:
        raise ValueError(f"{len(u)} samples are too few for {block_rows} block rows")
    a, c, sv = subspace_ac(u, y, order, block_rows)
    b = least_squares_b(a, c, u, y)
    return DiscreteModel(a=a, b=b, c=c, dt=float(dt), singular_values=sv)


def continuous_params(model: DiscreteModel) -> HammersteinParams:
    """G(s) of the ZOH-equivalent continuous model as :class:`HammersteinParams` (order 1..3)."""
    n = model.a.shape[0]
    if not 1 <= n <= 3:
        raise IdentificationError(f"order {n}: the Hammerstein model supports 1..3")
    ac, bc = d2c_zoh(model.a, model.b, model.dt)
    num, den = signal.ss2tf(ac, bc, model.c, [[0.0]])
    den = den / den[0]
    b_desc = num[0][1:] / 1.0  # drop the s^n term (D = 0: it is zero to rounding)
    a = [0.0, 0.0, 0.0]
    b = [0.0, 0.0, 0.0]
    for k in range(n):  # coefficient of s^k
        a[k] = float(den[n - k].real)
        b[k] = float(b_desc[n - 1 - k].real)
    return HammersteinParams(order=n, a0=a[0], a1=a[1], a2=a[2], b0=b[0], b1=b[1], b2=b[2], y0=0.0)


def _factors(params: HammersteinParams, numerator_degree: int) -> tuple[np.ndarray, float]:
    """Refinement parameters: log factor coefficients of the denominator, scaled numerator.

    The denominator is written as (s + p) (s^2 + c1 s + c0) for order 3,
    (s^2 + c1 s + c0) for order 2 and (s + p) for order 1, each coefficient as its
    logarithm: a stable denominator is then unconstrained, a real pair can turn
    into a complex one continuously, and the coefficients, which differ by
    orders of magnitude (a0 = 837 vs a2 = 92.5 for ch3_2), are equally scaled.
    """
    n = params.order
    roots = np.roots(params.denominator)
    if np.any(roots.real >= 0.0):
        raise IdentificationError(f"unstable or marginal pole(s) {plain_numbers(roots, 6)} 1/s: cannot refine")
    x = []
    if n in (1, 3):
        real = roots[np.abs(roots.imag) <= 1e-12 * np.abs(roots)].real
        slow = real[np.argmax(real)]  # the slowest real pole is the thermal one
        x.append(np.log(-slow))
        roots = np.delete(roots, np.flatnonzero(roots == slow)[0])
    if n >= 2:
        quad = np.real(np.poly(roots))
        x.extend([np.log(quad[1]), np.log(quad[2])])
    scale = abs(params.b0) or max(abs(params.b0), abs(params.b1), abs(params.b2))
    b = [params.b0, params.b1, params.b2][: numerator_degree + 1]
    return np.concatenate([x, np.asarray(b) / scale]), scale


def _from_factors(order: int, x: np.ndarray, scale: float) -> HammersteinParams:
    den = np.array([1.0])
    k = 0
    if order in (1, 3):
        den = np.polymul(den, [1.0, np.exp(x[0])])
        k = 1
    if order >= 2:
        den = np.polymul(den, [1.0, np.exp(x[k]), np.exp(x[k + 1])])
    a = list(den[::-1][:order]) + [0.0] * (3 - order)
    b = list(x[order:] * scale) + [0.0] * (3 - len(x[order:]))
    a, b = [float(c) for c in a], [float(c) for c in b]
    return HammersteinParams(order=order, a0=a[0], a1=a[1], a2=a[2], b0=b[0], b1=b[1], b2=b[2], y0=0.0)


def _least_squares(params: HammersteinParams, dt: float, u: np.ndarray, y: np.ndarray, m: int) -> HammersteinParams:
    """Levenberg-Marquardt on the simulation error over the factors of :func:`_factors`, from ``params``."""
    order = params.order
    norm = np.linalg.norm(y - y.mean()) or 1.0
    start, scale = _factors(params, m)

    def residual(x: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            r = (simulate_u(_from_factors(order, x, scale), dt, u) - y) / norm
        return np.where(np.isfinite(r), r, 1e3)

    result = optimize.least_squares(residual, start, method="lm", xtol=1e-10, ftol=1e-10)
    logger.debug("Levenberg-Marquardt: %d evaluations, %s", result.nfev, result.message)
    return _from_factors(order, result.x, scale)


def refine(params: HammersteinParams, dt: float, u, y, numerator_degree: int | None = None) -> HammersteinParams:
    """Output-error refinement of G(s): minimise ||y - G[u]|| over the poles and numerator.

    The model is simulated exactly as the fit ratio does it (ZOH at ``dt``
    [s], at rest at the start).  For white measurement noise the minimiser is
    the maximum-likelihood estimate (what MATLAB's ``ssest``/``tfest`` do after
    an ``n4sid`` start); the subspace estimate is consistent but not efficient,
    and weakly excited fast modes (the mechanical pair of ``ch3_2``, about
    0.02 % of y) need this step to come within a few percent.  Two stages:

    1. SRIVC (:func:`tcpa_fmi.identification.srivc.srivc`) from the poles of
       ``params``: a fixed-point iteration of linear instrumental-variable
       steps whose fixed point is, for white noise, the output-error optimum.
       It crosses the flat valley in which weakly excited fast poles lie in a
       few tens of cheap steps, where a gradient method from a poor N4SID start
       needs hundreds of simulations of the record (tens of seconds).
    2. Levenberg-Marquardt (:func:`scipy.optimize.least_squares`, finite
       differences) from the SRIVC model, over log factor coefficients of the
       denominator and the numerator coefficients (see :func:`_factors`): the
       exact optimum of the ZOH simulation error.

    Parameters
    ----------
    params : HammersteinParams
        Starting model (the N4SID or SRIVC estimate), stable.
    dt : float
        Sample time of ``u`` and ``y`` [s].
    u : array_like
        Squared-voltage input [V^2].
    y : array_like
        Measured output [%].
    numerator_degree : int, optional
        Degree m of the numerator, 0..order-1 (default order-1, all zeros free);
        0 is the thesis's structure b0 / (s^n + ...), which also removes two
        weakly determined parameters that trade off against the fast poles.

    Returns
    -------
    HammersteinParams
        The refined model, or ``params`` if refinement did not lower the error
        (judged when the numerator structure is that of ``params``).
    """
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    order = params.order
    m = order - 1 if numerator_degree is None else numerator_degree
    if not 0 <= m < order:
        raise ValueError(f"numerator_degree = {numerator_degree} must be in 0..{order - 1}")
    _factors(params, m)  # a stable start with a real slow pole, or IdentificationError
    start = params
    try:
        start = srivc(u, y, dt, np.roots(params.denominator), m).params
        _factors(start, m)
    except (SrivcError, IdentificationError) as exc:
        logger.warning("SRIVC stage failed (%s); Levenberg-Marquardt from the starting model", exc)
        start = params
    refined = _least_squares(start, dt, u, y, m)
    if m == order - 1:
        errors = [np.sum((simulate_u(p, dt, u) - y) ** 2) for p in (refined, params)]
        if errors[0] > errors[1]:
            logger.warning("output-error refinement did not lower the error; keeping the starting model")
            return params
    return refined


def srivc_start_poles(model: DiscreteModel) -> np.ndarray:
    """Continuous start poles for SRIVC from a discrete model without a ZOH equivalent [1/s].

    Each discrete pole z off the closed negative real axis maps to log(z) / dt
    (a slow thermal pole near z = 1 does); each one on it (a noise-driven fast mode)
    is replaced by a fast real pole at -1 / (2 dt), half the decimated sample rate.
    """
    eig = linalg.eigvals(model.a)
    on_axis = (np.abs(eig.imag) < 1e-12 * np.maximum(1.0, np.abs(eig))) & (eig.real <= 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        mapped = np.log(eig.astype(complex)) / model.dt
    fast = -1.0 / (2.0 * model.dt)
    return np.where(on_axis, fast, mapped)


def _n4sid_params(model: DiscreteModel) -> tuple[HammersteinParams | None, str | None]:
    """The continuous N4SID model, or None and the reason it is unusable (no ZOH equivalent, unstable)."""
    try:
        params = continuous_params(model)
    except NoZohEquivalentError as exc:
        return None, str(exc)
    poles = np.roots(params.denominator)
    if np.any(poles.real >= 0.0):
        return None, f"the continuous N4SID model has unstable or marginal pole(s) {plain_numbers(poles)} 1/s"
    return params, None


def identify(
    data: PulseResponse,
    order: int,
    decimation: int = DEFAULT_DECIMATION,
    block_rows: int = DEFAULT_BLOCK_ROWS,
    refine_output_error: bool = True,
    numerator_degree: int | None = None,
) -> Identification:
    """Identify G(s) of the Hammerstein model y = G[v^2] from a pulse response.

    N4SID with ZOH conversion to continuous time first; if that gives no valid
    continuous model (a discrete pole on the negative real axis, or an unstable
    one), SRIVC directly in continuous time (module docstring, step 5).  The
    result's ``method`` says which path was taken.

    Parameters
    ----------
    data : PulseResponse
        Validated record (see :mod:`tcpa_fmi.identification.data`), at rest at its start.
    order : int
        Order n of G(s), 1..3 (chosen by the caller, as the thesis did).
    decimation : int
        Integer decimation of the record before the subspace step (see module
        docstring); the identification sample time is ``decimation * data.dt`` [s].
    block_rows : int
        Block rows of the Hankel matrices.
    refine_output_error : bool
        Refine the estimate by :func:`refine` on the full-rate record
        (default).  False gives the plain N4SID + ZOH model, as the thesis's
        MATLAB ``n4sid`` did (or the plain SRIVC model if N4SID has none).
    numerator_degree : int, optional
        Numerator degree (see :func:`refine`); 0 is the thesis's
        b0 / (s^n + ...).  Below order - 1 it needs ``refine_output_error``
        on the N4SID path; SRIVC estimates that structure directly.

    Returns
    -------
    Identification
        G(s) as HammersteinParams, its fit ratio on the full-rate record, the
        discrete model, the method used.

    Raises
    ------
    IdentificationDataError
        If the record is too short for the order.
    IdentificationError
        If no real continuous model of that order results.
    """
    if order not in (1, 2, 3):
        raise ValueError(f"order = {order} must be 1, 2 or 3")
    if isinstance(decimation, bool) or not isinstance(decimation, (int, np.integer)) or decimation < 1:
        raise ValueError(f"decimation = {decimation} must be an integer >= 1")
    decimation = int(decimation)
    if not refine_output_error and numerator_degree not in (None, order - 1):
        raise ValueError("numerator_degree < order - 1 needs refine_output_error=True")
    check_length(data, order, block_rows, decimation)
    u_d, y_d = decimate_record(data.u, data.y, decimation)
    if np.ptp(u_d) == 0.0:
        raise IdentificationDataError(f"{data.source}: column 'v' is constant after decimation by {decimation}")
    model = n4sid(u_d, y_d, order, data.dt * decimation, block_rows)
    n4sid_params, problem = _n4sid_params(model)
    if n4sid_params is not None:
        method = METHOD_N4SID_REFINED if refine_output_error else METHOD_N4SID
        start = n4sid_params
    else:
        logger.info("%s: %s; falling back to SRIVC", data.source, problem)
        method = METHOD_SRIVC_REFINED if refine_output_error else METHOD_SRIVC
        try:
            start = srivc(data.u, data.y, data.dt, srivc_start_poles(model), numerator_degree).params
        except SrivcError as exc:
            raise IdentificationError(
                f"{data.source}: no order-{order} model: N4SID: {problem}; SRIVC: {exc}. Try another "
                f"decimation (now {decimation}: --decimate / decimation=) or a lower order"
            ) from exc
    params = refine(start, data.dt, data.u, data.y, numerator_degree) if refine_output_error else start
    problems = params.problems()
    if problems:
        raise IdentificationError(f"{data.source}: identified model is invalid: {'; '.join(problems)}")
    fit = model_fit(params, data.time, data.v, data.y)
    logger.info("%s: order %d (%s), poles %s, fit %.2f %%", data.source, order, method,
                plain_numbers(np.roots(params.denominator)), fit)
    return Identification(params=params, fit_pct=fit, discrete=model, source=data.source, n4sid_params=n4sid_params,
                          method=method, n4sid_problem=problem, decimation=decimation)
