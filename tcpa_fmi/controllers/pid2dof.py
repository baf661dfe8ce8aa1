"""2-DOF PID control of the antagonistic actuator (SPEC 2.6; thesis eqs. 44-53, Fig. 56).

At each sample k (step h), with r the reference and y the measured displacement [%]:

    y_ref = G_r r                       reference model 1/(Ts_r s + 1)^2 (eq. 44)
    u_FF  = G_FF r                      feedforward G_OL^-1 G_r (eqs. 46-47), biproper
    e     = y_ref - y                   (eq. 52)
    u_FB  = Kp e + Ki I + D             PID (eq. 48); D = Kd s/(Tf s + 1) [e], filtered derivative
    u_c   = u_FF + u_FB                 (eq. 53), or u_FF alone with ``feedback = false``
    u     = sat(u_c) in [-v_max, v_max],  v1 = clamp(u, 0, v_max),  v2 = clamp(-u, 0, v_max)  (eq. 40)
    I    <- I + h e                     forward Euler, as in the PI of chapter 3

G_r and the derivative filter are discretised exactly for inputs held over
the step (ZOH), like the plants; G_FF advances the same way but outputs the
mean of its continuous output over the step (:func:`step_average_discretize`,
which explains why).  G_r is strictly proper, so y_ref
depends on r up to the previous sample; u_FF and D have direct feedthrough
from r and from y.  The gains come from :func:`tcpa_fmi.synthesis.pole_placement.pid_gains`.

Derivative filter time constant: Tf = 5 ms (preset ``ch4_2``).  Its pole at
-1/Tf = -200 1/s is about 20 times the magnitude of the placed poles
(10.5 1/s), so with the thesis's gains the closed-loop poles stay within
15 % of the design ((-7.60 +/- 6.77 j) and -12.1 instead of
(-7.42 +/- 7.42 j) and -10.5) while the derivative's high-frequency gain
Kd/Tf = 806 V/% stays bounded (with Tf = 2 ms the poles would be within 5 %,
but sensor noise of 0.001 % would already move u by a few volts).
No anti-windup: with the thesis's 0..3 % references the pair needs at most
about 7 V and the output stays inside [-10, 10] V after the first samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from tcpa_fmi.bounds import Bound, Checked
from tcpa_fmi.controllers.antagonistic_p import split
from tcpa_fmi.synthesis import pole_placement
from tcpa_fmi.models.lti import DiscreteStateSpace, State, expm, realize, trim_leading_zeros, zoh_discretize


@dataclass(frozen=True)
class Pid2DofParams(Checked):
    """Parameters of the 2-DOF PID controller.

    Attributes
    ----------
    b0, a1, a0 : float
        Design model G_OL = b0/(s^2 + a1 s + a0) (eq. 45) [%/(V s^2)], [1/s], [1/s^2].
    poles : tuple of 3 complex
        Desired closed-loop poles [1/s] (eqs. 49-51).
    Ts_r : float
        Time constant of G_r [s], > 0.
    Tf : float
        Derivative filter time constant [s], > 0.
    v_max : float
        Voltage limit of each element [V], > 0.
    feedback : bool
        Add the PID; false = feedforward alone (Fig. 57).
    """

    b0: float = pole_placement.OpenLoopModel().b0
    a1: float = pole_placement.OpenLoopModel().a1
    a0: float = pole_placement.OpenLoopModel().a0
    poles: tuple[complex, complex, complex] = pole_placement.THESIS_POLES
    Ts_r: float = pole_placement.THESIS_TS_R
    Tf: float = 0.005
    v_max: float = 10.0
    feedback: bool = True
    bounds = tuple(Bound(name, "> 0", together=True) for name in ("Ts_r", "Tf", "v_max"))

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        model = pole_placement.OpenLoopModel(self.b0, self.a1, self.a0)
        return model.problems() + pole_placement.pole_problems(self.poles) + super().problems()

    @property
    def model(self) -> pole_placement.OpenLoopModel:
        """The design model G_OL."""
        return pole_placement.OpenLoopModel(self.b0, self.a1, self.a0)


class Pid2DofState(NamedTuple):
    """Controller state at one sample."""

    x_ref: State
    """State of the reference model G_r."""
    x_ff: State
    """State of the feedforward G_FF."""
    integral: float
    """Integral of e [% s]."""
    x_d: State
    """State of the derivative filter."""


class Pid2DofOutput(NamedTuple):
    """Controller outputs of one sample."""

    y_ref: float
    """Reference model output G_r r [%]."""
    u_ff: float
    """Feedforward voltage [V]."""
    u_fb: float
    """Feedback (PID) voltage [V], 0 with feedback off."""
    u: float
    """Saturated control signal [V], u = v1 - v2."""
    v1: float
    """Voltage of element 1 [V]."""
    v2: float
    """Voltage of element 2 [V]."""
    e: float
    """Tracking error y_ref - y [%]."""


@dataclass(frozen=True)
class Pid2Dof:
    """Designed controller: gains and the discretised filters for one sample time.

    Attributes
    ----------
    params : Pid2DofParams
    gains : PidGains
        Gains from pole placement.
    ref_model, ff, deriv : DiscreteStateSpace
        ZOH discretisations of G_r, G_FF and Kd s/(Tf s + 1).
    """

    params: Pid2DofParams
    gains: pole_placement.PidGains
    ref_model: DiscreteStateSpace = field(repr=False)
    ff: DiscreteStateSpace = field(repr=False)
    deriv: DiscreteStateSpace = field(repr=False)

    @property
    def dt(self) -> float:
        """Sample time [s]."""
        return self.ff.dt


def design(params: Pid2DofParams, dt: float) -> Pid2Dof:
    """Compute the gains (eqs. 49-51) and discretise G_r, G_FF and the D filter for ``dt`` [s]."""
    params.validated()
    gains = pole_placement.pid_gains(params.model, params.poles)
    gr_num, gr_den = pole_placement.reference_model(params.Ts_r)
    ff_num, ff_den = pole_placement.feedforward(params.model, params.Ts_r)
    return Pid2Dof(
        params=params,
        gains=gains,
        ref_model=zoh_discretize(gr_num, gr_den, dt),
        ff=step_average_discretize(ff_num, ff_den, dt),
        deriv=zoh_discretize((gains.Kd, 0.0), (params.Tf, 1.0), dt),
    )


def step_average_discretize(num, den, dt: float) -> DiscreteStateSpace:
    """Discretise a proper G(s) so that the output is the mean of the continuous output over the step.

    The state advances exactly as with :func:`zoh_discretize` (input held), but
    the output at sample k is (1/h) integral over [t_k, t_k + h] of C x(t) + D u
    instead of its value at t_k.  Used for the feedforward G_FF, whose
    high-frequency gain 1/(b0 Ts_r^2) = 3134 V/% turns every held step of r
    into a 10 ms spike: holding the spike's starting value over the step would
    feed the plant too much area (about D dr/dt h/2, 1.5 V on the thesis's
    sine, 0.5 % of error), holding its mean feeds the right impulse, so the
    nominal plant then follows G_r r to O(h^2).

    Parameters
    ----------
    num, den : sequence of float
        G(s), descending powers of s, proper.
    dt : float
        Sample time [s], > 0.
    """
    zoh = zoh_discretize(num, den, dt)
    n = zoh.order
    a, b, _, d = realize(trim_leading_zeros(num), den)   # the observable form zoh_discretize builds
    block = np.zeros((3 * n, 3 * n))
    block[:n, :n] = a * dt
    block[:n, n:2 * n] = np.eye(n) * dt
    block[n:2 * n, 2 * n:] = np.eye(n) * dt
    e = expm(block)
    # e[:n, n:2n] = integral_0^h e^{A t} dt; e[:n, 2n:] = integral_0^h integral_0^t e^{A s} ds dt;
    # with c = (1, 0, ..., 0) the averaged output row is the first row of each block.
    c_avg = tuple(float(v) / dt for v in e[0, n:2 * n])
    d_avg = d + sum(float(e[0, 2 * n + k]) * float(b[k]) for k in range(n)) / dt
    return DiscreteStateSpace(a=zoh.a, b=zoh.b, c=c_avg, d=d_avg, dt=float(dt), rest=zoh.rest)


def initial_state(ctrl: Pid2Dof) -> Pid2DofState:
    """All filters and the integral at rest."""
    return Pid2DofState(ctrl.ref_model.zero_state(), ctrl.ff.zero_state(), 0.0, ctrl.deriv.zero_state())


def pid2dof_output(ctrl: Pid2Dof, state: Pid2DofState, r: float, y: float) -> Pid2DofOutput:
    """Outputs at the current sample for reference ``r`` and measured displacement ``y`` [%]."""
    y_ref = ctrl.ref_model.output(state.x_ref)
    u_ff = ctrl.ff.output(state.x_ff, r)
    e = y_ref - y
    if ctrl.params.feedback:
        g = ctrl.gains
        u_fb = g.Kp * e + g.Ki * state.integral + ctrl.deriv.output(state.x_d, e)
    else:
        u_fb = 0.0
    u, v1, v2 = split(u_ff + u_fb, ctrl.params.v_max)
    return Pid2DofOutput(y_ref, u_ff, u_fb, u, v1, v2, e)


def pid2dof_update(ctrl: Pid2Dof, state: Pid2DofState, out: Pid2DofOutput, r: float, dt: float) -> Pid2DofState:
    """State at the next sample.

    Parameters
    ----------
    ctrl : Pid2Dof
    state : Pid2DofState
        State at this sample.
    out : Pid2DofOutput
        This sample's outputs, from :func:`pid2dof_output`.
    r : float
        Reference [%] at this sample.
    dt : float
        Sample time [s] (the integral's step; the filters are discretised for ``ctrl.dt``).
    """
    return Pid2DofState(
        ctrl.ref_model.step(state.x_ref, r),
        ctrl.ff.step(state.x_ff, r),
        state.integral + dt * out.e,
        ctrl.deriv.step(state.x_d, out.e),
    )
