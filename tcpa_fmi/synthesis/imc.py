"""Internal model control design (SPEC 2.3; thesis eqs. 36-37).

For a stable, minimum-phase, strictly proper model G_D(s) = num(s)/den(s) of
relative degree n, the reference model is

    F(s)   = 1 / (lambda s + 1)^n                     (eq. 36, n = 3 for ch3_4)
    G_C(s) = F(s) G_D(s)^-1 = den(s) / (num(s) (lambda s + 1)^n)    (eq. 37)

n equal to the relative degree makes G_C exactly proper (biproper).  G_C
inverts G_D, so a pole of G_D in the closed right half plane would make the
internal model unstable and a zero there would make G_C unstable: both are
rejected.  Polynomials are numpy coefficient arrays, descending powers of s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tcpa_fmi.errors import ParameterError

Poly = tuple[float, ...]


@dataclass(frozen=True)
class ImcDesign:
    """An IMC design: the model, the reference model F and the controller G_C.

    Attributes
    ----------
    plant_num, plant_den : tuple of float
        G_D(s), descending powers of s.
    lam : float
        Time constant lambda of F [s].
    n : int
        Relative degree of G_D = order of F.
    filter_num, filter_den : tuple of float
        F(s) = 1/(lambda s + 1)^n.
    controller_num, controller_den : tuple of float
        G_C(s) = F(s)/G_D(s), biproper.
    """

    plant_num: Poly
    plant_den: Poly
    lam: float
    n: int
    filter_num: Poly
    filter_den: Poly
    controller_num: Poly
    controller_den: Poly


def _trim(poly: Sequence[float]) -> np.ndarray:
    p = np.trim_zeros(np.asarray(poly, dtype=float), "f")
    return p if p.size else np.zeros(1)


def relative_degree(num: Sequence[float], den: Sequence[float]) -> int:
    """deg(den) - deg(num) of a transfer function."""
    return (_trim(den).size - 1) - (_trim(num).size - 1)


def model_problems(num: Sequence[float], den: Sequence[float], label: str = "G_D") -> list[str]:
    """Why G_D = num/den cannot be inverted by IMC (empty if it can).

    Parameters
    ----------
    num, den : sequence of float
        Coefficients of G_D, descending powers of s.
    label : str
        How the messages name the model (e.g. the parameter names ``"a0..a2, b0"``).
    """
    n, d = _trim(num), _trim(den)
    if not (np.all(np.isfinite(n)) and np.all(np.isfinite(d))):
        return [f"{label}: coefficients must be finite"]
    if not np.any(n):
        return [f"{label}: numerator is zero, the model has no input"]
    if relative_degree(n, d) < 1:
        return [f"{label}: the model must be strictly proper (relative degree >= 1)"]
    found = []
    for pole in np.roots(d):
        if pole.real >= 0:
            found.append(f"{label}: pole at s = {_fmt(pole)} is not in the open left half plane (unstable model)")
    for zero in np.roots(n) if n.size > 1 else ():
        if zero.real >= 0:
            found.append(f"{label}: zero at s = {_fmt(zero)} is not in the open left half plane (G_D^-1 unstable)")
    return found


def _fmt(z: complex) -> str:
    return f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z.real:.6g}{z.imag:+.6g}j"


def reference_model(lam: float, n: int) -> tuple[Poly, Poly]:
    """F(s) = 1/(lam s + 1)^n as (num, den) for lam [s] > 0."""
    den = np.array([1.0])
    for _ in range(n):
        den = np.polymul(den, [lam, 1.0])
    return (1.0,), tuple(float(c) for c in den)


def design_imc(num: Sequence[float], den: Sequence[float], lam: float, label: str = "G_D") -> ImcDesign:
    """IMC controller G_C = F G_D^-1 with F = 1/(lam s + 1)^n, n = relative degree of G_D.

    Parameters
    ----------
    num, den : sequence of float
        G_D(s), descending powers of s.
    lam : float
        Time constant of the reference model [s], > 0.
    label : str
        Name of the model in error messages.

    Raises
    ------
    ParameterError
        If lam <= 0 or G_D has poles or zeros in the closed right half plane.
    """
    found = [] if (math.isfinite(lam) and lam > 0) else [f"lambda = {float(lam)} must be > 0"]
    found += model_problems(num, den, label)
    if found:
        raise ParameterError(found)
    return imc_controller(num, den, lam)


def imc_controller(num: Sequence[float], den: Sequence[float], lam: float) -> ImcDesign:
    """The IMC design of :func:`design_imc` without its checks, for a model already known to be invertible.

    The ImcController checks its model with the Routh-Hurwitz inequalities
    (:func:`tcpa_fmi.models.lti.routh_hurwitz_problems`) instead of the roots.
    """
    n_poly, d_poly = _trim(num), _trim(den)
    n = relative_degree(n_poly, d_poly)
    f_num, f_den = reference_model(lam, n)
    c_den = np.polymul(n_poly, f_den)
    return ImcDesign(
        plant_num=tuple(float(c) for c in n_poly), plant_den=tuple(float(c) for c in d_poly),
        lam=float(lam), n=n, filter_num=f_num, filter_den=f_den,
        controller_num=tuple(float(c) for c in d_poly), controller_den=tuple(float(c) for c in c_den),
    )


def rise_time_factor(n: int) -> float:
    """10-90 % rise time of 1/(lambda s + 1)^n in units of lambda (4.22 for n = 3).

    The step response is the Erlang/gamma CDF P(n, t/lambda); its quantiles give the crossings.
    (SciPy is imported here, not at module level: this module runs inside the pythonfmu
    ImcController, which must not import SciPy, see fmus/README.md.)
    """
    from scipy import special

    return float(special.gammaincinv(n, 0.9) - special.gammaincinv(n, 0.1))
