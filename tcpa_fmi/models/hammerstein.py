"""Hammerstein TCPA model (SPEC 1.1; thesis eqs. 7-9, 12, 18-19, 32-33).

Joule heating makes the actuator respond to the electrical power, so the
voltage enters squared: u = v^2 [V^2], y = G(s)[u + d] with

    G(s) = (b2 s^2 + b1 s + b0) / (s^n + a_{n-1} s^{n-1} + ... + a0),  n = order in 1..3,

y the contraction [%] and d an input disturbance [V^2].  Only the
coefficients up to the order are used: for n = 1, G = b0/(s + a0); for n = 2,
(b1 s + b0)/(s^2 + a1 s + a0); for n = 3 the full form.  G is strictly proper,
so y depends on the state only, never directly on v.
"""

from __future__ import annotations

from dataclasses import dataclass

from tcpa_fmi.bounds import Bound, Checked, show
from tcpa_fmi.models.lti import DiscreteStateSpace, State, zoh_discretize


@dataclass(frozen=True)
class HammersteinParams(Checked):
    """Parameters of the Hammerstein TCPA model.

    Attributes
    ----------
    order : int
        Order n of G(s), 1..3.
    a0, a1, a2 : float
        Denominator coefficients of G(s) [1/s^n ... 1/s]; only a_0..a_{n-1} are used.
    b0, b1, b2 : float
        Numerator coefficients of G(s) [%/(V^2 s^n) ...]; only b_0..b_{n-1} are used.
    y0 : float
        Initial displacement [%]: the model starts at rest at the equilibrium
        that produces y0 (0 means unheated).
    """

    order: int = 3
    a0: float = 836.9
    a1: float = 2269.0
    a2: float = 92.5
    b0: float = 94.44
    b1: float = 0.0
    b2: float = 0.0
    y0: float = 0.0
    bounds = (
        Bound("a0"), Bound("a1"), Bound("a2"), Bound("b0"), Bound("b1"), Bound("b2"), Bound("y0"),
        lambda p: ([f"b0..b{p.order - 1} are all 0: the model has no input"]
                   if all(b == 0.0 for b in p.numerator) else []),
        lambda p: [f"y0 = {show(p.y0)} needs a0 != 0 (a pure integrator has no equilibrium)"]
        if p.a0 == 0.0 and p.y0 != 0.0 else [],
    )

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        if self.order not in (1, 2, 3):
            return [f"order = {self.order!r} must be 1, 2 or 3"]
        return super().problems()

    @property
    def numerator(self) -> tuple[float, ...]:
        """Numerator coefficients of G(s), descending powers of s."""
        return (self.b2, self.b1, self.b0)[3 - self.order :]

    @property
    def denominator(self) -> tuple[float, ...]:
        """Denominator coefficients of G(s), descending powers of s (monic)."""
        return (1.0,) + (self.a2, self.a1, self.a0)[3 - self.order :]

    @property
    def dc_gain(self) -> float:
        """G(0) = b0/a0 [%/V^2]."""
        return self.b0 / self.a0


def discretize(params: HammersteinParams, dt: float) -> DiscreteStateSpace:
    """Exact ZOH discretisation of G(s) for sample time ``dt`` [s]."""
    return zoh_discretize(params.numerator, params.denominator, dt)


def initial_state(params: HammersteinParams, system: DiscreteStateSpace) -> State:
    """State at rest producing the displacement ``params.y0`` [%]."""
    if params.y0 == 0.0:
        return system.zero_state()
    return system.steady_state(params.y0 / params.dc_gain)


def joule_input(v: float, d: float = 0.0) -> float:
    """Squared-voltage input u = v^2 + d [V^2] for a voltage ``v`` [V] and disturbance ``d`` [V^2]."""
    return v * v + d
