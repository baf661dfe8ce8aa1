"""Exact zero-order-hold stepping of single-input single-output LTI systems.

A continuous transfer function is realised in observable canonical form and
discretised with the input held over the step: the matrix exponential of the
augmented system [[A, B], [0, 0]] dt.  Stepping the discrete system is then
exact for a piecewise-constant input: the result does not depend on the step
size.

Everything here is plain Python on floats, with no NumPy or SciPy: the
pythonfmu FMUs run it inside foreign host processes (where importing SciPy
from an FMU call made one host in ten abort at exit, see ``fmus/README.md``),
and ``fmus/runtime/tcpa_math.c`` implements the same algorithms operation
for operation, so both FMU flavors compute the same matrices:

- :func:`realize`: observable canonical form, y = x[0] for a strictly proper G;
- :func:`expm`: scaling and squaring with an 18-term Taylor series
  (infinity norm scaled to <= 0.5, truncation error below 1e-22);
- the steady state per unit input in closed form from the continuous
  realisation (A x + B = 0), not by solving the ill-conditioned (I - A_d) x = B_d.

For the orders used here (<= 3) stepping with tuples of floats is several
times faster than a NumPy call per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from operator import mul
from typing import Sequence

from tcpa_fmi.errors import ParameterError

State = tuple[float, ...]
Matrix = list[list[float]]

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


def realize(num: Sequence[float], den: Sequence[float]) -> tuple[Matrix, list[float], list[float], float]:
    """Observable canonical form (A, B, C, D) of a proper G(s) = num(s)/den(s).

    Parameters
    ----------
    num, den : sequence of float
        Polynomial coefficients in descending powers of s; ``len(num) <= len(den)``,
        ``den[0] != 0`` (normalised here).

    Returns
    -------
    a : list of list of float
        n x n, first column -den[1:]/den[0], ones on the superdiagonal.
    b : list of float
        num[i+1] - den[i+1] num[0] (after normalisation and padding of num).
    c : list of float
        (1, 0, ..., 0): y = x[0] + D u.
    d : float
        High-frequency gain num[0] (0 for a strictly proper G).
    """
    n = len(den) - 1
    lead = den[0]
    dn = [v / lead for v in den]
    nm = [0.0] * (n + 1 - len(num)) + [v / lead for v in num]
    d = nm[0]
    a = [[0.0] * n for _ in range(n)]
    for i in range(n):
        a[i][0] = -dn[i + 1]
        if i + 1 < n:
            a[i][i + 1] = 1.0
    b = [nm[i + 1] - dn[i + 1] * d for i in range(n)]
    c = [1.0] + [0.0] * (n - 1)
    return a, b, c, d


def matmul(x: Matrix, y: Matrix) -> Matrix:
    """Product of two square matrices, accumulated in index order (as in C)."""
    n = len(x)
    out = [[0.0] * n for _ in range(n)]
    for i in range(n):
        xi, oi = x[i], out[i]
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += xi[k] * y[k][j]
            oi[j] = acc
    return out


def expm(m: Matrix) -> Matrix:
    """Matrix exponential by scaling and squaring of an 18-term Taylor series.

    Raises
    ------
    ParameterError
        If the result is not finite (coefficients so large that e^(A dt) overflows).
    """
    n = len(m)
    norm = max(sum(abs(v) for v in row) for row in m) if n else 0.0
    if not math.isfinite(norm):
        raise ParameterError(["the system matrix is not finite: no discretisation"])
    squarings = 0
    while norm > 0.5 and squarings < _MAX_SQUARINGS:
        norm *= 0.5
        squarings += 1
    scale = math.ldexp(1.0, -squarings)
    a = [[v * scale for v in row] for row in m]
    result = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    term = [row[:] for row in result]
    for k in range(1, _TAYLOR_TERMS + 1):
        term = matmul(term, a)
        inv_k = 1.0 / k
        for i in range(n):
            ti, ri = term[i], result[i]
            for j in range(n):
                ti[j] *= inv_k
                ri[j] += ti[j]
    for _ in range(squarings):
        result = matmul(result, result)
    if not all(math.isfinite(v) for row in result for v in row):
        raise ParameterError(["e^(A dt) overflows: the model's coefficients are too large for this step"])
    return result


def rest_state(a: Matrix, b: Sequence[float]) -> tuple[float, ...] | None:
    """State at rest per unit input of an observable canonical form (A x + B = 0), None if a0 = 0.

    Row n-1 gives x[0] = b[n-1] / den_n, then row i gives x[i+1] = den_{i+1} x[0] - b[i].
    """
    n = len(b)
    if n == 0:
        return ()
    if a[n - 1][0] == 0.0:
        return None
    x0 = b[n - 1] / -a[n - 1][0]
    return (x0,) + tuple(-a[i][0] * x0 - b[i] for i in range(n - 1))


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
    num = list(num)
    while len(num) > 1 and num[0] == 0.0:
        num.pop(0)
    a, b, c, d = realize(num, den)
    n = len(b)
    aug = [[0.0] * (n + 1) for _ in range(n + 1)]
    for i in range(n):
        for j in range(n):
            aug[i][j] = a[i][j] * dt
        aug[i][n] = b[i] * dt
    e = expm(aug)
    return DiscreteStateSpace(
        a=tuple(tuple(e[i][:n]) for i in range(n)),
        b=tuple(e[i][n] for i in range(n)),
        c=tuple(c),
        d=float(d),
        dt=float(dt),
        rest=rest_state(a, b),
    )
