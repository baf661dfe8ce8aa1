"""Exact zero-order-hold stepping of single-input single-output LTI systems.

A continuous transfer function is realised in observable canonical form and
discretised with the input held over the step: the matrix exponential of the
augmented system [[A, B], [0, 0]] dt.  Stepping the discrete system is then
exact for a piecewise-constant input: the result does not depend on the step
size.

The matrix exponential, :func:`expm`, is scaling and squaring of an 18-term
Taylor series on NumPy arrays (infinity norm scaled to <= 0.5, truncation
error below 1e-22, so the result is exact to rounding), its products summed
in index order (:func:`matmul`).  It is written here
rather than taken from ``scipy.linalg.expm`` because this module runs inside
the pythonfmu FMUs, which must not import SciPy (importing it from an FMU call
made one host in ten abort at exit, see ``fmus/README.md``); code outside the
FMUs (design, identification, tests) uses ``scipy.linalg.expm``, which agrees
with it to rounding.  The native flavor's C (``fmus/runtime``) computes the
same exponential with the same operations, so the two flavors agree to
rounding (compared as numbers, 1e-12 of the range).

The steady state per unit input comes in closed form from the continuous
realisation (A x + B = 0), not by solving the ill-conditioned (I - A_d) x = B_d.
The discrete matrices are stored as tuples of floats: for the orders used
here (<= 3) stepping with tuples is several times faster than a NumPy call
per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from operator import mul
from typing import Sequence

import numpy as np

from tcpa_fmi.errors import ParameterError

State = tuple[float, ...]

_TAYLOR_TERMS = 18
_MAX_SQUARINGS = 1100


@dataclass(frozen=True)
class DiscreteStateSpace:
    """x[k+1] = A x[k] + B u[k],  y[k] = C x[k] + D u[k].

    Attributes
    ----------
    a : tuple of tuple of float
        State matrix A, row by row.
    b : tuple of float
        Input vector B.
    c : tuple of float
        Output vector C.
    d : float
        Feedthrough D.
    dt : float
        Sample time [s] the matrices were computed for.
    rest : tuple of float or None
        State at rest per unit of constant input (None: the system integrates).
    """

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    d: float
    dt: float
    rest: tuple[float, ...] | None = None

    @property
    def order(self) -> int:
        """Number of states."""
        return len(self.b)

    def zero_state(self) -> State:
        """The state at rest."""
        return (0.0,) * self.order

    def step(self, x: State, u: float) -> State:
        """Advance one sample with the input ``u`` held constant over it."""
        return tuple(sum(map(mul, row, x)) + bi * u for row, bi in zip(self.a, self.b))

    def output(self, x: State, u: float = 0.0) -> float:
        """Output at the current sample."""
        return sum(map(mul, self.c, x)) + self.d * u

    def steady_state(self, u: float) -> State:
        """State at rest under a constant input ``u``.

        Raises
        ------
        ParameterError
            If the system has a pole at s = 0 (no rest under a constant input).
        """
        if self.rest is None:
            raise ParameterError(["the model has a pole at s = 0: no steady state under a constant input"])
        return tuple(r * u for r in self.rest)


def realize(num: Sequence[float], den: Sequence[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Observable canonical form (A, B, C, D) of a proper G(s) = num(s)/den(s).

    Parameters
    ----------
    num, den : sequence of float
        Polynomial coefficients in descending powers of s; ``len(num) <= len(den)``,
        ``den[0] != 0`` (normalised here).

    Returns
    -------
    a : ndarray
        n x n, first column -den[1:]/den[0], ones on the superdiagonal.
    b : ndarray
        num[i+1] - den[i+1] num[0] (after normalisation and padding of num).
    c : ndarray
        (1, 0, ..., 0): y = x[0] + D u.
    d : float
        High-frequency gain num[0] (0 for a strictly proper G).
    """
    den = np.asarray(den, dtype=float)
    n = den.size - 1
    dn = den / den[0]
    nm = np.concatenate([np.zeros(n + 1 - len(num)), np.asarray(num, dtype=float) / den[0]])
    d = float(nm[0])
    a = np.eye(n, k=1)
    a[:, 0] = -dn[1:]
    return a, nm[1:] - dn[1:] * d, np.eye(1, n)[0], d


def matmul(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """x @ y summed over the inner index in order, one rounding per product and per sum.

    ``np.matmul`` goes through BLAS, whose kernels sum in blocks and fuse
    multiply-adds; this keeps the product the plain dot product that the
    native flavor's C computes too, so both flavors discretise to the same
    numbers (the orders here are at most 9).
    """
    out = np.zeros((x.shape[0], y.shape[1]))
    for k in range(x.shape[1]):
        out = out + x[:, k:k + 1] * y[k:k + 1, :]
    return out


def expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of an 18-term Taylor series.

    Raises
    ------
    ParameterError
        If the result is not finite (coefficients so large that e^(A dt) overflows).
    """
    m = np.asarray(m, dtype=float)
    norm = float(np.abs(m).sum(axis=1).max()) if m.size else 0.0
    if not math.isfinite(norm):
        raise ParameterError(["the system matrix is not finite: no discretisation"])
    squarings = 0
    while norm > 0.5 and squarings < _MAX_SQUARINGS:
        norm *= 0.5
        squarings += 1
    a = m * math.ldexp(1.0, -squarings)
    result = np.eye(len(m))
    term = np.eye(len(m))
    for k in range(1, _TAYLOR_TERMS + 1):
        term = matmul(term, a) * (1.0 / k)
        result = result + term
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(squarings):
            result = matmul(result, result)
    if not np.all(np.isfinite(result)):
        raise ParameterError(["e^(A dt) overflows: the model's coefficients are too large for this step"])
    return result


def rest_state(a: np.ndarray, b: np.ndarray) -> tuple[float, ...] | None:
    """State at rest per unit input of an observable canonical form (A x + B = 0), None if a0 = 0.

    Row n-1 gives x[0] = b[n-1] / den_n, then row i gives x[i+1] = den_{i+1} x[0] - b[i].
    """
    n = len(b)
    if n == 0:
        return ()
    if a[n - 1][0] == 0.0:
        return None
    x0 = float(b[n - 1] / -a[n - 1][0])
    return (x0,) + tuple(float(-a[i][0] * x0 - b[i]) for i in range(n - 1))


def zoh_discretize(num: Sequence[float], den: Sequence[float], dt: float) -> DiscreteStateSpace:
    """Discretise G(s) = num(s)/den(s) exactly for a zero-order-held input.

    The realisation is the observable canonical form (y = x[0] for a strictly
    proper G), so a change of coefficients between steps keeps y continuous.

    Parameters
    ----------
    num, den : sequence of float
        Polynomial coefficients in descending powers of s; ``den`` monic or not.
    dt : float
        Sample time [s], > 0.

    Returns
    -------
    DiscreteStateSpace
    """
    a, b, c, d = realize(trim_leading_zeros(num), den)
    n = len(b)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a * dt
    aug[:n, n] = b * dt
    e = expm(aug)
    return DiscreteStateSpace(
        a=tuple(tuple(float(v) for v in e[i, :n]) for i in range(n)),
        b=tuple(float(v) for v in e[:n, n]),
        c=tuple(float(v) for v in c),
        d=float(d),
        dt=float(dt),
        rest=rest_state(a, b),
    )


def trim_leading_zeros(poly: Sequence[float]) -> list[float]:
    """The coefficients without leading zeros (at least one coefficient kept)."""
    poly = list(poly)
    while len(poly) > 1 and poly[0] == 0.0:
        poly.pop(0)
    return poly


def routh_hurwitz_problems(coefficients: Sequence[float], names: Sequence[str]) -> list[str]:
    """Why the monic s^n + a_{n-1} s^{n-1} + ... + a_0 (n = 1..3) has a root outside the open left half plane.

    The Routh-Hurwitz inequalities, one problem per violated inequality:
    n = 1: a0 > 0; n = 2: a1 > 0, a0 > 0; n = 3: a0 > 0, a2 > 0, a2 a1 > a0.
    The native flavor checks the same inequalities with the same words.

    Parameters
    ----------
    coefficients : sequence of float
        (a_0, ..., a_{n-1}), finite.
    names : sequence of str
        How the messages name each coefficient (e.g. ``("a0", "a1", "a2")``).
    """
    a = [float(v) for v in coefficients]
    order = len(a)
    checks = {1: (0,), 2: (1, 0), 3: (0, 2)}[order]
    found = [f"{names[i]} = {a[i]!r}: the model is unstable (Routh-Hurwitz: {names[i]} > 0)"
             for i in checks if not a[i] > 0.0]
    if order == 3 and not a[2] * a[1] > a[0]:
        found.append(f"{names[2]} {names[1]} = {a[2] * a[1]!r} <= {names[0]} = {a[0]!r}: the model is unstable "
                     f"(Routh-Hurwitz: {names[2]} {names[1]} > {names[0]})")
    return found
