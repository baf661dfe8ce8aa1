"""Exact zero-order-hold stepping of single-input single-output LTI systems.

A continuous transfer function is converted to a state-space realisation and
discretised with the input held over the step (the matrix exponential of the
augmented system, :func:`scipy.signal.cont2discrete` with ``method="zoh"``).
Stepping the discrete system is then exact for a piecewise-constant input:
the result does not depend on the step size.

The discrete matrices are stored as tuples of floats and stepped with plain
Python arithmetic: for the orders used here (<= 3) that is several times
faster than a NumPy call per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from operator import mul
from typing import Sequence

import numpy as np
from scipy import signal

State = tuple[float, ...]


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
    """

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    d: float
    dt: float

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
        """State at rest under a constant input ``u`` (solves (I - A) x = B u)."""
        a = np.array(self.a)
        x = np.linalg.solve(np.eye(self.order) - a, np.array(self.b) * u)
        return tuple(float(v) for v in x)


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
    # scipy returns the controllable canonical form; its transpose, the observable
    # form, has y = x[0], so y stays continuous when coefficients change mid-run.
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    ac, bc, cc, d = signal.tf2ss(num, den)
    a, b, c = ac.T, cc.T, bc.T
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="zoh")
    return DiscreteStateSpace(
        a=tuple(tuple(float(v) for v in row) for row in ad),
        b=tuple(float(v) for v in bd[:, 0]),
        c=tuple(float(v) for v in cd[0, :]),
        d=float(dd[0, 0]),
        dt=float(dt),
    )
