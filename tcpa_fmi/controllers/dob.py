"""PI control with a disturbance observer (SPEC 2.2; thesis eqs. 20-28, 30).

Nominal model G(s) = b/(s + a), low-pass filter Q(s) = 1/(Tc s + 1).  At each
sample k (step h):

    u_FB  = Kp e + Ki I,  e = r - y           PI of :mod:`tcpa_fmi.controllers.pi` (eq. 21, Ki = Kp/T_I)
    d_hat = [Q G^-1]_d y - [Q]_d u             estimated input disturbance (eq. 26)
    u_c   = u_FB - d_hat                       (eq. 27)
    u     = sat(u_c) in [u_min, u_max]         applied power (eq. 22)
    v     = sqrt(u)                            inverse Joule compensator (eq. 20)

Q G^-1 = (s + a)/(b (Tc s + 1)) is biproper: its ZOH discretisation has a
feedthrough D = 1/(b Tc), so d_hat reacts to y at the current sample.  Q is
strictly proper, so its output depends on past u only: u -> d_hat -> u_c -> u
has no algebraic loop.  Both filters are ZOH-discretised with
:func:`tcpa_fmi.models.lti.zoh_discretize`; u is the *applied* (saturated)
signal, so saturation is not mistaken for a disturbance.

Anti-windup: off by default.  The thesis's controller (eq. 21) is a plain PI
and its figures show no windup effects; with the DOB the estimate uses the
saturated u, so the observer itself does not wind up, only the PI integral
can.  ``anti_windup = True`` applies the eq. 16 feedback to the deficit of the
*total* signal, z = e - (u_c - u)/Kp, with u_c = u_FB - d_hat.

Integrator: forward Euler, I <- I + h z, as in the PI module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked
from tcpa_fmi.controllers import pi
from tcpa_fmi.controllers.saturation import saturate, voltage_from_power
from tcpa_fmi.models.lti import DiscreteStateSpace, State, zoh_discretize


@dataclass(frozen=True)
class DobParams(Checked):
    """Parameters of the PI + disturbance observer (defaults: preset ``ch3_3``).

    Attributes
    ----------
    a : float
        Pole of the nominal model G = b/(s + a) [1/s], finite.
    b : float
        Gain of the nominal model [%/(V^2 s)], > 0.
    Tc : float
        Time constant of Q = 1/(Tc s + 1) [s], > 0.
    Kp : float
        Proportional gain [V^2/%], >= 0.
    Ki : float
        Integral gain [V^2/(% s)], >= 0.
    u_min, u_max : float
        Saturation limits of u [V^2], 0 <= u_min < u_max.
    anti_windup : bool
        Apply the eq. 16 feedback to the total control signal.
    observer : bool
        Use the disturbance observer; off, d_hat = 0 and the controller is the
        plain PI of :mod:`tcpa_fmi.controllers.pi` it is compared with (Fig. 27).
    """

    a: float = 0.1399
    b: float = 0.09062
    Tc: float = 0.1
    Kp: float = 25.0
    Ki: float = 2.0
    u_min: float = 0.0
    u_max: float = 100.0
    anti_windup: bool = False
    observer: bool = True
    pi: pi.PiParams = field(init=False, repr=False, compare=False)
    """The feedback PI's parameters (with the sqrt compensator), derived from the above."""
    bounds = (
        Bound("a"),
        Bound("b", "> 0", ": the nominal model G = b/(s + a) needs a positive gain"),
        Bound("Tc", "> 0", ": Q = 1/(Tc s + 1) needs a positive time constant"),
    )

    def __post_init__(self):
        object.__setattr__(self, "pi", pi.PiParams(
            Kp=self.Kp, Ki=self.Ki, u_min=self.u_min, u_max=self.u_max,
            anti_windup=self.anti_windup, sqrt_compensation=True,
        ))

    def problems(self, Ts: float | None = None) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid).

        Parameters
        ----------
        Ts : float, optional
            Sample time [s]; given, the anti-windup loop is checked for it too.
            With the observer it is I <- I + Ts (u + d_hat - Ki I)/Kp while u
            saturates, d_hat independent of I: the PI's pole 1 - Ts Ki/Kp
            (:func:`tcpa_fmi.controllers.pi.anti_windup_problems`).
        """
        return super().problems() + self.pi.problems(Ts)


class DobOutput(NamedTuple):
    """Controller outputs of one sample."""

    u_fb: float
    """PI feedback signal u_FB [V^2]."""
    d_hat: float
    """Estimated input disturbance [V^2]."""
    u_c: float
    """Computed control signal u_FB - d_hat before saturation [V^2]."""
    u: float
    """Saturated control signal [V^2]."""
    v: float
    """Voltage to apply, sqrt(u) [V]."""


class DobState(NamedTuple):
    """Controller state at one sample."""

    integral: float
    """PI integrator state I [% s]."""
    x_y: State
    """State of [Q G^-1]_d driven by y."""
    x_u: State
    """State of [Q]_d driven by u."""


@dataclass(frozen=True)
class DobFilters:
    """The two ZOH-discretised observer filters."""

    q_ginv: DiscreteStateSpace
    """Q G^-1 = (s + a)/(b (Tc s + 1)), input y [%], output [V^2] (biproper)."""
    q: DiscreteStateSpace
    """Q = 1/(Tc s + 1), input u [V^2], output [V^2] (strictly proper)."""


def discretize(params: DobParams, dt: float) -> DobFilters:
    """ZOH discretisation of the observer filters for the sample time ``dt`` [s]."""
    return DobFilters(
        q_ginv=zoh_discretize((1.0, params.a), (params.b * params.Tc, params.b), dt),
        q=zoh_discretize((1.0,), (params.Tc, 1.0), dt),
    )


def initial_state(filters: DobFilters) -> DobState:
    """At rest: zero integral, zero filter states (y = 0, u = 0, d_hat = 0)."""
    return DobState(0.0, filters.q_ginv.zero_state(), filters.q.zero_state())


def dob_output(params: DobParams, filters: DobFilters, state: DobState, r: float, y: float) -> DobOutput:
    """Outputs at the current sample.

    Parameters
    ----------
    params : DobParams
    filters : DobFilters
        From :func:`discretize`.
    state : DobState
    r, y : float
        Reference and measured displacement [%].
    """
    u_fb = pi.pi_output(params.pi, state.integral, r, y).u_c
    d_hat = filters.q_ginv.output(state.x_y, y) - filters.q.output(state.x_u) if params.observer else 0.0
    u_c = u_fb - d_hat
    u = saturate(u_c, params.u_min, params.u_max)
    return DobOutput(u_fb, d_hat, u_c, u, voltage_from_power(u))


def dob_update(
    params: DobParams, filters: DobFilters, state: DobState, out: DobOutput, r: float, y: float, dt: float,
) -> DobState:
    """State at the next sample.

    Parameters
    ----------
    params : DobParams
    filters : DobFilters
    state : DobState
    out : DobOutput
        This sample's outputs, from :func:`dob_output`.
    r, y : float
        Reference and measured displacement [%] at this sample.
    dt : float
        Sample time [s].
    """
    integral = pi.pi_update(params.pi, state.integral, pi.PiOutput(out.u_c, out.u, out.v), r, y, dt)
    return DobState(integral, filters.q_ginv.step(state.x_y, y), filters.q.step(state.x_u, out.u))
