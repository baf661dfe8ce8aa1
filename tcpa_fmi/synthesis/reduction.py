"""Model reduction for the first-order designs (PI pole placement, DOB nominal model).

A TCPA model G(s) = num(s)/den(s) of order n <= 3 is a slow thermal pole times
a fast mechanical part (SPEC 1.1: ``ch3_2`` = thermal -0.3745 times
-46.06 +/- 10.62j).  The first-order model kept for a design is the dominant
pole with the static gain of the full model::

    G_1(s) = b / (s + a),   a = -p_dom,   b = a G(0),

p_dom the real pole of ``den`` closest to the origin.  It matches G at s = 0
exactly and at frequencies well below the next pole; every design made on it
is verified on the full model (margins of the sampled loop and the FMU
co-simulation), never on G_1 alone.  A first-order model is returned as is.
Plain NumPy (this package's mathematics runs inside pythonfmu slaves).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tcpa_fmi.errors import ParameterError


@dataclass(frozen=True)
class FirstOrderModel:
    """G_1(s) = b/(s + a).

    Attributes
    ----------
    a : float
        Pole magnitude [1/s], > 0 for a stable model.
    b : float
        Numerator [%/(V^2 s)].
    how : str
        How it was obtained (``"the model itself"`` or the reduction applied).
    """

    a: float
    b: float
    how: str = "the model itself"

    @property
    def dc_gain(self) -> float:
        """G_1(0) = b/a [%/V^2]."""
        return self.b / self.a


def _trim(poly: Sequence[float]) -> np.ndarray:
    p = np.trim_zeros(np.asarray(poly, dtype=float), "f")
    return p if p.size else np.zeros(1)


def dc_gain(num: Sequence[float], den: Sequence[float]) -> float:
    """G(0) = num(0)/den(0) of a transfer function (descending powers of s)."""
    n, d = _trim(num), _trim(den)
    if d[-1] == 0.0:
        raise ParameterError([f"den(0) = 0: the model has a pole at s = 0, no static gain (den = {d.tolist()})"])
    return float(n[-1] / d[-1])


def first_order(num: Sequence[float], den: Sequence[float], label: str = "plant") -> FirstOrderModel:
    """The first-order model b/(s + a) a design on ``num/den`` uses (see the module docstring).

    Parameters
    ----------
    num, den : sequence of float
        G(s), descending powers of s, stable.
    label : str
        Names the model in error messages.

    Raises
    ------
    ParameterError
        If G is unstable, has no real pole, or no static gain.
    """
    n, d = _trim(num), _trim(den)
    poles = np.roots(d)
    if poles.size == 0:
        raise ParameterError([f"{label}: den = {d.tolist()} has no pole, not a dynamic model"])
    unstable = [p for p in poles if p.real >= 0]
    if unstable:
        raise ParameterError([f"{label}: pole at s = {complex(unstable[0]):.6g} is not in the open left half plane "
                              "(unstable model): the first-order designs need a stable plant"])
    k = dc_gain(n, d)
    if poles.size == 1 and n.size == 1:
        return FirstOrderModel(a=float(d[1] / d[0]), b=float(n[0] / d[0]))
    real = [p.real for p in poles if abs(p.imag) <= 1e-9 * max(1.0, abs(p))]
    if not real:
        raise ParameterError([f"{label}: no real pole (poles {', '.join(f'{complex(p):.6g}' for p in poles)}): "
                              "no dominant thermal pole to keep"])
    a = -max(real)
    others = sorted(abs(p) for p in poles if abs(p.real + a) > 1e-9 * max(1.0, a) or abs(p.imag) > 1e-9)
    ratio = f", next pole {others[0] / a:.3g} x faster" if others else ""
    how = (f"dominant pole s = {-a:.6g} kept with the static gain G(0) = {k:.6g} "
           f"(order {poles.size} -> 1{ratio})")
    return FirstOrderModel(a=float(a), b=float(a * k), how=how)
