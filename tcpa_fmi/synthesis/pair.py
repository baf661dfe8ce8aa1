"""The antagonistic pair's voltage model, composed from its force and mechanics models (SPEC 1.3, 2.6).

The pair (``ch4_2*``: two ``TcpaForce`` FMUs feeding one ``AntagonisticMechanics``)
is, per element i (thesis section 4.2.1, eqs. 41-43)::

    f_i = G_VF,i v_i,    G_VF,i = G_VY,i / G_FY,i = (b0_vy / b0_fy) (s^2 + a1_fy s + a0_fy) / (s^2 + a1_vy s + a0_vy)
    y = G_FY,m / elements (f1 - f2 + f_load),    G_FY,m = b0_fy,m / (s^2 + a1_fy,m s + a0_fy,m)

(``TcpaForce`` holds its own copy of G_FY, ``AntagonisticMechanics`` the mechanics'
one; ``elements = 2`` halves the mechanics, ``elements = 1`` ignores f2).  So the
voltage model of element i, v_i [V] -> y [%], is

    G_OL,i = G_VF,i G_FY,m / elements
           = (b0_vy b0_fy,m / (b0_fy elements)) (s^2 + a1_fy s + a0_fy) / ((s^2 + a1_vy s + a0_vy) (s^2 + a1_fy,m s + a0_fy,m)),

and when the force's G_FY denominator is the mechanics' (as in every thesis preset)
it cancels: G_OL,i = b0 / (s^2 + a1 s + a0) with b0 = b0_vy b0_fy,m / (b0_fy elements),
a1 = a1_vy, a0 = a0_vy: for ``ch4_2``, G_VY / 2 = 3.19045 / (s^2 + 12.49 s + 7.709),
the model the ``Pid2Dof`` controller is designed on (its ``[pid2dof]`` b0, a1, a0).
With the Pid2Dof's split (eq. 40: v1 = max(u, 0), v2 = max(-u, 0)) and equal
elements, y = G_OL u.  Plain NumPy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

FORCE_KEYS = ("b0_vy", "a1_vy", "a0_vy", "b0_fy", "a1_fy", "a0_fy")
"""Parameters of a ``TcpaForce`` (table ``[force]``) the model reads."""
MECHANICS_KEYS = ("b0_fy", "a1_fy", "a0_fy")
"""Parameters of an ``AntagonisticMechanics`` (table ``[mechanics]``) the model reads, with ``elements``."""


@dataclass(frozen=True)
class ElementModel:
    """Voltage model v_i [V] -> y [%] of one element of the pair.

    Attributes
    ----------
    num, den : tuple of float
        G_OL,i(s), descending powers of s, den monic; second order (num of length 1) when the G_FY cancel.
    """

    num: tuple[float, ...]
    den: tuple[float, ...]

    @property
    def second_order(self) -> bool:
        """True for b0/(s^2 + a1 s + a0)."""
        return len(self.den) == 3 and len(self.num) == 1

    def coefficients(self) -> dict[str, float]:
        """``b0``, ``a1``, ``a0`` of a second-order model (the ``[pid2dof]`` table's names)."""
        if not self.second_order:
            raise ValueError(f"the model {self.text()} is not b0/(s^2 + a1 s + a0)")
        return {"b0": self.num[0], "a1": self.den[1], "a0": self.den[2]}

    def text(self) -> str:
        """The transfer function as text, e.g. ``3.19045/(s^2 + 12.49 s + 7.709)``."""
        return f"({_poly(self.num)})/({_poly(self.den)})"

    def equals(self, other: "ElementModel", rel_tol: float = 1e-9) -> bool:
        """Same transfer function (num/den cross-multiplied), coefficients to ``rel_tol``."""
        left = np.polymul(self.num, other.den)
        right = np.polymul(other.num, self.den)
        if left.size != right.size:
            return False
        scale = max(float(np.max(np.abs(left))), float(np.max(np.abs(right))))
        return bool(np.all(np.abs(left - right) <= rel_tol * scale))


def element_model(force: Mapping[str, Any], mechanics: Mapping[str, Any], elements: int) -> ElementModel:
    """G_OL,i of the element driven through ``force`` (see the module docstring).

    Parameters
    ----------
    force : mapping
        ``b0_vy``, ``a1_vy``, ``a0_vy`` [G_VY: %/(V s^2), 1/s, 1/s^2] and ``b0_fy``, ``a1_fy``, ``a0_fy``
        [the force model's G_FY: %/(N s^2), 1/s, 1/s^2] of the ``TcpaForce``.
    mechanics : mapping
        ``b0_fy``, ``a1_fy``, ``a0_fy`` of the ``AntagonisticMechanics`` (one element's G_FY).
    elements : int
        The mechanics' ``elements``: 2 halves G_FY (the pair), 1 keeps it (a single element).
    """
    b0_vy, a1_vy, a0_vy, b0_fy, a1_fy, a0_fy = (float(force[k]) for k in FORCE_KEYS)
    mb0, ma1, ma0 = (float(mechanics[k]) for k in MECHANICS_KEYS)
    gain = b0_vy * mb0 / (b0_fy * elements)
    if math.isclose(a1_fy, ma1, rel_tol=1e-12, abs_tol=0.0) and math.isclose(a0_fy, ma0, rel_tol=1e-12, abs_tol=0.0):
        return ElementModel((gain,), (1.0, a1_vy, a0_vy))
    num = tuple(gain * c for c in (1.0, a1_fy, a0_fy))
    den = tuple(float(c) for c in np.polymul([1.0, a1_vy, a0_vy], [1.0, ma1, ma0]))
    return ElementModel(num, den)


def _poly(coefficients: tuple[float, ...]) -> str:
    n = len(coefficients) - 1
    terms = []
    for i, c in enumerate(coefficients):
        power = n - i
        if c == 0.0 and power != n:
            continue
        s = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        value = "" if (c == 1.0 and power > 0) else f"{c:.6g}"
        terms.append(f"{value} {s}".strip() if value and s else (value or s))
    return " + ".join(terms)
