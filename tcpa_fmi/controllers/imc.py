"""Internal model control and feedforward-only control (SPEC 2.3, 2.4; thesis eqs. 33-39).

Model G_D = b0/(s^n + ... + a0) of order n = 1..3 (the thesis's n = 3: b0/(s^3 + a2 s^2 + a1 s + a0);
unused coefficients are 0: a2 = 0 selects n = 2, b0/(s^2 + a1 s + a0), and a2 = a1 = 0 n = 1, b0/(s + a0),
which no stable higher-order model can be, since Routh-Hurwitz needs a2 > 0 for n = 3 and a1 > 0 for n = 2),
reference model F = 1/(lambda s + 1)^n, controller G_C = F G_D^-1 (:mod:`tcpa_fmi.synthesis.imc`); both ZOH-discretised
with :func:`tcpa_fmi.models.lti.zoh_discretize` (subscript d).  At each sample:

    e_M = y - G_D,d u        model error (eq. 38); 0 with feedforward = True (SPEC 2.4)
    u_c = G_C,d (r - e_M)    (eq. 39); G_C is biproper: feedthrough from r and y
    u   = sat(u_c)           (eq. 35)
    v   = sqrt(u)            (eq. 34)

G_D is strictly proper, so the internal model's output depends on past u only:
there is no algebraic loop through y -> e_M -> u_c -> u.

Desired output ``y_desired``: the output of the discrete reference model
realised as the cascade G_D,d G_C,d driven by r (a feedforward copy of G_C,d
followed by a copy of G_D,d, both unsaturated).  On the nominal plant without
saturation the loop reproduces it exactly: e_M = 0, u = G_C,d r, y = G_D,d u,
so y == y_desired to machine precision.  The product of the two ZOH
discretisations is not the ZOH discretisation F_d of F (the ZOH does not
commute with the cascade: G_C's output is not piecewise constant), so
y_desired equals F_d r only to within the sampling error, about 1e-4 of the
step height at 1 ms and lambda = 0.5 s (measured in the tests).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked, greater
from tcpa_fmi.controllers.saturation import saturate, voltage_from_power
from tcpa_fmi.synthesis import imc as imc_design
from tcpa_fmi.models.lti import DiscreteStateSpace, State, routh_hurwitz_problems, zoh_discretize


@dataclass(frozen=True)
class ImcParams(Checked):
    """Parameters of the IMC / feedforward controller (defaults: preset ``ch3_4``).

    Attributes
    ----------
    lam : float
        Time constant lambda of F = 1/(lambda s + 1)^n [s], > 0 (FMU variable ``lambda``).
    a0, a1, a2 : float
        Denominator of G_D [1/s^n .. 1/s]: poles in the open left half plane, checked by
        the Routh-Hurwitz inequalities of the order (n = 3: a0 > 0, a2 > 0, a2 a1 > a0; no root
        finding); a2 = 0 gives the order n = 2, a2 = a1 = 0 the order 1 (see the module docstring).
    b0 : float
        Numerator of G_D [%/(V^2 s^3)], != 0.
    u_min, u_max : float
        Saturation limits of u [V^2], 0 <= u_min < u_max.
    feedforward : bool
        Cut the feedback path (e_M := 0): u_c = G_C r (SPEC 2.4).
    """

    lam: float = 0.5
    a0: float = 44.09
    a1: float = 1003.0
    a2: float = 371.1
    b0: float = 42.09
    u_min: float = 0.0
    u_max: float = 100.0
    feedforward: bool = False

    @property
    def numerator(self) -> tuple[float, ...]:
        """Numerator of G_D, descending powers of s."""
        return (self.b0,)

    @property
    def order(self) -> int:
        """Order n of G_D: 3, or 2 when a2 = 0, or 1 when a2 = a1 = 0."""
        return 3 if self.a2 != 0.0 else 2 if self.a1 != 0.0 else 1

    @property
    def denominator(self) -> tuple[float, ...]:
        """Denominator of G_D, descending powers of s (monic), of degree :attr:`order`."""
        return (1.0,) + (self.a2, self.a1, self.a0)[3 - self.order:]

    bounds = (
        Bound("lam", "> 0", " (time constant of F = 1/(lambda s + 1)^n)", label="lambda"),
        Bound("a0"), Bound("a1"), Bound("a2"), Bound("b0"),
        lambda p: (["b0 = 0: the model G_D has no input"] if p.b0 == 0
                   else routh_hurwitz_problems((p.a0, p.a1, p.a2)[:p.order], ("a0", "a1", "a2"))),
        Bound("u_min"), Bound("u_max"),
        greater("u_max", "u_min"),
        Bound("u_min", ">= 0", " (v = sqrt(u))"),
    )


class ImcOutput(NamedTuple):
    """Controller outputs of one sample."""

    e_M: float
    """Model error y - G_D u [%] (0 in feedforward mode)."""
    u_c: float
    """Computed control signal before saturation [V^2]."""
    u: float
    """Saturated control signal [V^2]."""
    v: float
    """Voltage to apply, sqrt(u) [V]."""
    y_desired: float
    """Desired displacement G_D,d G_C,d r [%]."""


class ImcState(NamedTuple):
    """Controller state at one sample."""

    x_c: State
    """G_C,d driven by r - e_M."""
    x_m: State
    """Internal model G_D,d driven by the applied u."""
    x_ff: State
    """Reference-model copy of G_C,d driven by r."""
    x_yd: State
    """Reference-model copy of G_D,d driven by G_C,d r."""


@dataclass(frozen=True)
class ImcFilters:
    """The design and its ZOH-discretised blocks."""

    design: imc_design.ImcDesign
    g_c: DiscreteStateSpace
    """G_C = F G_D^-1, input [%], output [V^2] (biproper)."""
    g_d: DiscreteStateSpace
    """G_D, input [V^2], output [%] (strictly proper)."""


def discretize(params: ImcParams, dt: float) -> ImcFilters:
    """Design G_C for ``params`` and ZOH-discretise G_C and G_D for the sample time ``dt`` [s]."""
    design = imc_design.imc_controller(params.numerator, params.denominator, params.lam)
    return ImcFilters(
        design=design,
        g_c=zoh_discretize(design.controller_num, design.controller_den, dt),
        g_d=zoh_discretize(design.plant_num, design.plant_den, dt),
    )


def initial_state(filters: ImcFilters) -> ImcState:
    """At rest (r = y = u = 0)."""
    zc, zd = filters.g_c.zero_state(), filters.g_d.zero_state()
    return ImcState(zc, zd, zc, zd)


def imc_output(params: ImcParams, filters: ImcFilters, state: ImcState, r: float, y: float) -> ImcOutput:
    """Outputs at the current sample.

    Parameters
    ----------
    params : ImcParams
    filters : ImcFilters
        From :func:`discretize`.
    state : ImcState
    r, y : float
        Reference and measured displacement [%].
    """
    e_m = 0.0 if params.feedforward else y - filters.g_d.output(state.x_m)
    u_c = filters.g_c.output(state.x_c, r - e_m)
    u = saturate(u_c, params.u_min, params.u_max)
    return ImcOutput(e_m, u_c, u, voltage_from_power(u), filters.g_d.output(state.x_yd))


def imc_update(params: ImcParams, filters: ImcFilters, state: ImcState, out: ImcOutput, r: float) -> ImcState:
    """State at the next sample.

    Parameters
    ----------
    params : ImcParams
    filters : ImcFilters
    state : ImcState
    out : ImcOutput
        This sample's outputs, from :func:`imc_output`.
    r : float
        Reference [%] at this sample.
    """
    g_c, g_d = filters.g_c, filters.g_d
    u_ff = g_c.output(state.x_ff, r)
    return ImcState(
        x_c=g_c.step(state.x_c, r - out.e_M),
        x_m=g_d.step(state.x_m, out.u),
        x_ff=g_c.step(state.x_ff, r),
        x_yd=g_d.step(state.x_yd, u_ff),
    )
