"""Antagonistic TCPA actuator (SPEC 1.3; thesis section 4.2, eqs. 40-43).

Two identified second-order models (Fig. 43):

    G_FY(s) = b_fy / (s^2 + a1_fy s + a0_fy)     load force [N] -> displacement [%]   (eq. 41)
    G_VY(s) = b_vy / (s^2 + a1_vy s + a0_vy)     voltage [V]    -> displacement [%]   (eq. 42)

and the generated-force model computed from them (identification step 3):

    G_VF(s) = G_VY / G_FY = (b_vy / b_fy) (s^2 + a1_fy s + a0_fy) / (s^2 + a1_vy s + a0_vy)

which is biproper: the force responds to a voltage step at once, so the force
output of the :class:`ForceParams` model has direct feedthrough from v.  With
eqs. 41-42, G_VF = 2.4732e-4 (s^2 + 13.11 s + 2118) / (s^2 + 12.49 s + 7.709)
[N/V].  Eq. 43 as printed, (2.472 s^2 + 32.41 s + 5.236e3)/(s^2 + 12.49 s +
7.709), is 1e4 times this: the thesis dropped the 1e4 of eq. 41's numerator
(2.58e4) when dividing.  Only the quotient of eqs. 41-42 reproduces G_VY, so
that is what is used.

The actuator is the force models of the two elements in parallel feeding one
mechanical model (Fig. 44):

    y = G_FY,ant (f1 - f2 + f_load),   f_i = G_VF v_i,

with the mechanical parameters of the pair "half as large" (section 4.2.1),
G_FY,ant = G_FY / 2, hence y = G_VY (v1 - v2) / 2.  A single element is the
same mechanics with ``elements = 1``: y = G_FY (f1 + f_load) = G_VY v1.

All blocks are stepped exactly for inputs held over the step
(:func:`tcpa_fmi.models.lti.zoh_discretize`).  In a co-simulation the force
f_i is passed between FMUs at the communication points and held, although
inside the step it moves (G_VF is not a constant); the chain
force -> mechanics therefore equals the exact ZOH of G_VY (v1 - v2)/2 only up
to an O(h) difference, which the tests bound.  :func:`pair_voltage_system`
gives the exact reference.

Measured displacement: ``y = y_true + n`` with n white Gaussian noise of
standard deviation ``noise_sigma`` [%] from a seeded :class:`~tcpa_fmi.models.noise.NoiseGenerator`
(laser displacement meter, SPEC 1.2), one sample per communication point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tcpa_fmi.bounds import Bound, Checked, Choice, show
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models.lti import DiscreteStateSpace, zoh_discretize
from tcpa_fmi.models.noise import NoiseGenerator

# Eqs. 41-42 (also the defaults of the parameter classes below).
B_FY, A1_FY, A0_FY = 2.58e4, 13.11, 2.118e3
"""G_FY = 2.58e4 / (s^2 + 13.11 s + 2118), eq. 41 [%/N]."""
B_VY, A1_VY, A0_VY = 6.3809, 12.49, 7.709
"""G_VY = 6.3809 / (s^2 + 12.49 s + 7.709), eq. 42 [%/V]."""
EQ43_FACTOR = 1.0e4
"""Eq. 43 as printed divided by G_VY/G_FY from eqs. 41-42 (the dropped 1e4)."""


def second_order_bounds(b: str, a1: str, a0: str) -> tuple:
    """The rules of b / (s^2 + a1 s + a0) named by its parameters: an input, stable (Routh-Hurwitz), a static gain."""
    return (Bound(b), lambda p: [f"{b} = 0: the model has no input"] if getattr(p, b) == 0.0 else [],
            Bound(a1, "> 0", " (a stable, damped model)"), Bound(a0, "> 0", " (a stable model with a static gain)"))


@dataclass(frozen=True)
class ForceParams(Checked):
    """Generated-force model G_VF = G_VY / G_FY of one TCPA element.

    Attributes
    ----------
    b0_vy, a1_vy, a0_vy : float
        G_VY = b0_vy / (s^2 + a1_vy s + a0_vy) [%/V], eq. 42.
    b0_fy, a1_fy, a0_fy : float
        G_FY = b0_fy / (s^2 + a1_fy s + a0_fy) [%/N] of a single element, eq. 41.
    """

    b0_vy: float = B_VY
    a1_vy: float = A1_VY
    a0_vy: float = A0_VY
    b0_fy: float = B_FY
    a1_fy: float = A1_FY
    a0_fy: float = A0_FY

    bounds = (
        *second_order_bounds("b0_vy", "a1_vy", "a0_vy"), Bound("b0_fy"), Bound("a1_fy"), Bound("a0_fy"),
        lambda p: ["b0_fy = 0: G_FY has no input and G_VF = G_VY/G_FY is undefined"] if p.b0_fy == 0.0 else [],
        lambda p: [f"a1_fy = {show(p.a1_fy)}, a0_fy = {show(p.a0_fy)}: G_FY must be stable "
                   "(a1_fy >= 0, a0_fy > 0) for G_VF to be minimum phase"] if p.a1_fy < 0.0 or p.a0_fy <= 0.0 else [],
    )

    @property
    def numerator(self) -> tuple[float, float, float]:
        """Numerator of G_VF [N/V], descending powers of s."""
        g = self.b0_vy / self.b0_fy
        return (g, g * self.a1_fy, g * self.a0_fy)

    @property
    def denominator(self) -> tuple[float, float, float]:
        """Denominator of G_VF, descending powers of s (monic)."""
        return (1.0, self.a1_vy, self.a0_vy)

    @property
    def dc_gain(self) -> float:
        """G_VF(0) [N/V]."""
        return self.b0_vy * self.a0_fy / (self.b0_fy * self.a0_vy)


@dataclass(frozen=True)
class MechanicsParams(Checked):
    """Mechanical model G_FY of one element or of the antagonistic pair, with a noisy sensor.

    Attributes
    ----------
    b0_fy, a1_fy, a0_fy : float
        G_FY = b0_fy / (s^2 + a1_fy s + a0_fy) [%/N] of a single element, eq. 41.
    elements : int
        1 (single actuator, G_FY) or 2 (antagonistic pair, G_FY,ant = G_FY / 2).
    noise_sigma : float
        Standard deviation of the displacement sensor noise [%], >= 0.
    seed : int
        Seed of the noise generator.
    """

    b0_fy: float = B_FY
    a1_fy: float = A1_FY
    a0_fy: float = A0_FY
    elements: int = 2
    noise_sigma: float = 0.0
    seed: int = 1

    bounds = (
        Bound("b0_fy"), Bound("a1_fy"), Bound("a0_fy"), Bound("noise_sigma"),
        Choice("elements", (1, 2), "1 (single actuator) or 2 (antagonistic pair)"),
        *second_order_bounds("b0_fy", "a1_fy", "a0_fy"), Bound("noise_sigma", ">= 0"),
    )

    @property
    def numerator(self) -> tuple[float]:
        """Numerator of G_FY (elements = 1) or G_FY/2 (elements = 2) [%/N]."""
        return (self.b0_fy / self.elements,)

    @property
    def denominator(self) -> tuple[float, float, float]:
        """Denominator of G_FY, descending powers of s (monic)."""
        return (1.0, self.a1_fy, self.a0_fy)


def force_system(params: ForceParams, dt: float) -> DiscreteStateSpace:
    """Exact ZOH discretisation of G_VF (biproper: ``output(x, v)`` has feedthrough) for ``dt`` [s]."""
    return zoh_discretize(params.numerator, params.denominator, dt)


def mechanics_system(params: MechanicsParams, dt: float) -> DiscreteStateSpace:
    """Exact ZOH discretisation of G_FY or G_FY/2 (strictly proper) for ``dt`` [s]."""
    return zoh_discretize(params.numerator, params.denominator, dt)


def net_force(f1: float, f2: float, f_load: float, elements: int) -> float:
    """Force into the mechanical model [N]: f1 - f2 + f_load for the pair, f1 + f_load for one element."""
    return f1 - f2 + f_load if elements == 2 else f1 + f_load


def pair_voltage_system(b0_vy: float = B_VY, a1_vy: float = A1_VY, a0_vy: float = A0_VY,
                        dt: float = 0.001, elements: int = 2) -> DiscreteStateSpace:
    """Exact ZOH of the voltage -> displacement model: G_VY/2 (pair, input v1 - v2) or G_VY (single).

    Parameters
    ----------
    b0_vy, a1_vy, a0_vy : float
        G_VY coefficients (eq. 42).
    dt : float
        Sample time [s].
    elements : int
        2 for y = G_VY (v1 - v2)/2, 1 for y = G_VY v1.
    """
    return zoh_discretize((b0_vy / elements,), (1.0, a1_vy, a0_vy), dt)


def g_vf_printed() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Eq. 43 exactly as printed (numerator, denominator), 1e4 times G_VY/G_FY."""
    return (2.472, 32.41, 5.236e3), (1.0, 12.49, 7.709)


def perturbed_vy(gain_factor: float, slow_pole_factor: float,
                 b0_vy: float = B_VY, a1_vy: float = A1_VY, a0_vy: float = A0_VY) -> tuple[float, float, float]:
    """G_VY with its static gain and its slow (cooling) pole changed: the bench of ``ch4_2_bench``.

    Parameters
    ----------
    gain_factor : float
        Static gain G_VY(0) multiplied by this (1.08 = 8 % more displacement per volt).
    slow_pole_factor : float
        Slow real pole multiplied by this (0.85 = cooling 15 % slower); the fast pole is kept.
    b0_vy, a1_vy, a0_vy : float
        Nominal G_VY (eq. 42), overdamped (two real poles).

    Returns
    -------
    (b0_vy, a1_vy, a0_vy) of the perturbed model.
    """
    disc = a1_vy * a1_vy - 4.0 * a0_vy
    if disc <= 0:
        raise ParameterError([f"a1_vy = {a1_vy!r}, a0_vy = {a0_vy!r}: G_VY has no real slow pole"])
    root = math.sqrt(disc)
    slow, fast = (-a1_vy + root) / 2.0, (-a1_vy - root) / 2.0
    slow *= slow_pole_factor
    a1, a0 = -(slow + fast), slow * fast
    b0 = gain_factor * (b0_vy / a0_vy) * a0
    return b0, a1, a0


def sensor_noise(rng: NoiseGenerator, sigma: float) -> float:
    """One noise sample [%] of standard deviation ``sigma`` [%] (0 without drawing when sigma = 0)."""
    return rng.gauss(sigma) if sigma > 0.0 else 0.0
