"""Virtual bench ("lab plant"): the physical TCPA model of eqs. 1-2 plus the effects the
linear models leave out (SPEC 1.2; thesis sections 3.2.3, 3.3.3, 3.4.3).

State: temperature rise dT = T - T_amb [K], displacement y [%] and its rate y' [%/s].
With u = v^2 [V^2], wind speed w [m/s] and an extra load force F [N]:

    Cv dT/dt = u / R(dT) - h(dT, w) Sc dT                         (thermal, eq. 1)
    R(dT)    = R0 (1 + alpha_R dT)                                 (a few % over ~100 K)
    h(dT, w) = h0 + h_nat (|dT| / 1 K)^(1/4) + h_wind (|w| / 1 m/s)^(1/2)
    m x'' + d x' + k x = c dT - F,   x = y * 1 mm / 1 %            (mechanical, eq. 2)
    y <= y_max                                                     (coil-coil contact)
    y_meas = y + n,   n ~ N(0, sigma^2), one sample per step       (laser meter noise)

x is the contraction in metres; for the 100 mm actuator 1 % = 1 mm, so in % units
y'' = (1000 (c dT - F) - d y' - k y) / m.  h combines natural convection, growing
with dT (the laminar-boundary-layer 1/4 power law), and forced convection growing
with the square root of the wind speed.  ``load`` F is the force *added* to the
nominal weight of the preset; the nominal weight sets the rest length (y = 0) and
is part of the moving mass m.  A positive F stretches the actuator.

Coil-coil contact: when y reaches y_max the coil is solid; y is clamped to y_max and
a contracting velocity is set to zero.  It releases as soon as the force pulls back.

Integration: fixed-step classical RK4 with the inputs held over the step, on
plain Python floats, with ``substeps`` sub-steps per step chosen so that
h * |lambda| <= 0.25 for the fastest of the mechanical rate and an upper bound of
the thermal rate over the operating range (:func:`thermal_rate_bound`; error
< 1e-7 % for the presets, see the tests; the mechanics set the count for every
preset).  Parameters needing more than :data:`MAX_SUBSTEPS` sub-steps per 1 ms
step are refused by :meth:`LabPlantParams.problems`.  The noise is drawn from a
caller-owned :class:`~tcpa_fmi.models.noise.NoiseGenerator` built from ``seed`` (the
generator the native FMU implements in C): one sample at the start and one
per step, so the same seed gives the same sequence in both FMU flavors.

Small-signal model: :func:`linearize` gives the transfer function from u to y at
the equilibrium for a constant voltage, wind and load,

    G(s) = b0 / ((s + lambda_th)(s^2 + (d/m) s + k/m)),   b0 = 1000 c / (m R Cv),
    lambda_th = [Sc (h + 0.25 h_nat dT^(1/4)) + u R0 alpha_R / R^2] / Cv,

which is the Yip-Niemeyer structure of SPEC 1.1 (a2 = d/m + lambda_th, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked, show
from tcpa_fmi.models.noise import NoiseGenerator

MM_PER_PCT = 1.0
"""Displacement of the 100 mm actuator per % of strain [mm/%]: 1 % = 1 mm."""

_M_PER_PCT = MM_PER_PCT / 1000.0
_RK4_RATE_STEP = 0.25
"""Largest h * |lambda| of the fastest mode (mechanical or thermal) per RK4 sub-step."""
MAX_SUBSTEPS = 10_000
"""Most RK4 sub-steps per 1 ms step: parameters whose rates need more are refused."""
_CAP_STEP = 0.001
"""The step [s] :data:`MAX_SUBSTEPS` refers to (the 1 ms communication step)."""

DT_RANGE = 250.0
"""Largest temperature rise [K] of the operating range the thermal rate is bounded over.

Nylon 6,6, the TCPA's fibre, melts at about 260 degC, some 240 K above room temperature;
with |alpha_R| <= 0.002 the resistance stays >= R0 / 2 up to here (it would reach 0 at
500 K for alpha_R = -0.002).  Above it the convective rate grows only as dT^(1/4)."""
U_RANGE = 400.0
"""Largest v^2 [V^2] of the operating range: (20 V)^2, twice the 10 V limit of every
controller preset (u_max = 100 V^2)."""
WIND_RANGE = 20.0
"""Largest wind speed [m/s] of the operating range (section 3.3 uses 1.5 m/s; 20 m/s is a gale)."""


_POSITIVE = ("Cv", "R0", "Sc", "m", "k", "c", "y_max")
_NON_NEGATIVE = ("h0", "h_nat", "h_wind", "d", "sigma")
@dataclass(frozen=True)
class LabPlantParams(Checked):
    """Parameters of the lab plant (defaults: preset ``lab_ch3_2``).

    Attributes
    ----------
    Cv : float
        Effective heat capacity [J/K], > 0.
    R0 : float
        Electrical resistance at T_amb [ohm], > 0.
    alpha_R : float
        Temperature coefficient of the resistance [1/K], |alpha_R| <= 0.002.
    Sc : float
        Cooling surface [m^2], > 0.
    h0 : float
        Constant part of the heat transfer coefficient [W/(m^2 K)], >= 0.
    h_nat : float
        Natural-convection coefficient at dT = 1 K [W/(m^2 K)], >= 0; grows as dT^(1/4).
    h_wind : float
        Forced-convection coefficient at 1 m/s [W/(m^2 K)], >= 0; grows as sqrt(wind).
    m : float
        Moving mass (actuator and nominal weight) [kg], > 0.
    d : float
        Damping [N s/m], >= 0.
    k : float
        Stiffness [N/m], > 0.
    c : float
        Thermal contraction force per kelvin [N/K], > 0.
    y_max : float
        Contraction at coil-coil contact [%], > 0.
    sigma : float
        Standard deviation of the displacement sensor noise [%], >= 0.
    seed : int
        Seed of the sensor noise, >= 0.
    T_amb : float
        Ambient temperature [degC].
    """

    Cv: float = 0.03194
    R0: float = 73.5
    alpha_R: float = 4.0e-4
    Sc: float = 1.0e-4
    h0: float = 77.32
    h_nat: float = 15.67
    h_wind: float = 0.0
    m: float = 0.02
    d: float = 1.843
    k: float = 44.69
    c: float = 4.469e-3
    y_max: float = 20.0
    sigma: float = 0.003
    seed: int = 1
    T_amb: float = 23.0
    bounds = (
        *(Bound(name) for name in _POSITIVE + _NON_NEGATIVE + ("alpha_R", "T_amb")),
        *(Bound(name, "> 0") for name in _POSITIVE), *(Bound(name, ">= 0") for name in _NON_NEGATIVE),
        lambda p: ([f"alpha_R = {show(p.alpha_R)} must be within +/-0.002 1/K (a few % over ~100 K)"]
                   if abs(p.alpha_R) > 0.002 else []),
        lambda p: (["h0 = 0 and h_nat = 0: no cooling in standing air, the temperature would not settle"]
                   if p.h0 == 0 and p.h_nat == 0 else []),
        lambda p: [f"seed = {p.seed!r} must be >= 0"] if p.seed < 0 else [],
    )

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        found = super().problems()
        if not found:
            found += self._rate_problems()
        return found

    def _rate_problems(self) -> list[str]:
        """Rates too fast for :data:`MAX_SUBSTEPS` RK4 sub-steps per 1 ms step (valid values only)."""
        found = []
        tail = f"needs more than {MAX_SUBSTEPS} RK4 sub-steps per 1 ms step"
        rate = mechanical_rate(self)
        if not _CAP_STEP * rate / _RK4_RATE_STEP <= MAX_SUBSTEPS:
            found.append(f"d = {self.d!r}, k = {self.k!r}, m = {self.m!r}: the mechanical rate "
                         f"d/m + sqrt(k/m) = {rate!r} 1/s {tail}")
        rate = thermal_rate_bound(self)
        if not _CAP_STEP * rate / _RK4_RATE_STEP <= MAX_SUBSTEPS:
            found.append(f"Sc = {self.Sc!r}, h0 = {self.h0!r}, h_nat = {self.h_nat!r}, h_wind = {self.h_wind!r}, "
                         f"alpha_R = {self.alpha_R!r}, R0 = {self.R0!r}, Cv = {self.Cv!r}: the thermal rate "
                         f"reaches {rate!r} 1/s (dT <= {DT_RANGE!r} K, v^2 <= {U_RANGE!r} V^2, "
                         f"wind <= {WIND_RANGE!r} m/s) and {tail}")
        return found


class LabState(NamedTuple):
    """State of the lab plant at one sample."""

    dT: float
    """Temperature rise over ambient [K]."""
    y: float
    """True displacement [%]."""
    y_dot: float
    """Displacement rate [%/s]."""
    noise: float
    """Sensor noise of this sample [%]."""


class LabOutput(NamedTuple):
    """Outputs at one sample."""

    y: float
    """Measured displacement [%] (true plus noise)."""
    y_true: float
    """True displacement [%]."""
    T: float
    """Actuator temperature [degC]."""


def make_rng(params: LabPlantParams) -> NoiseGenerator:
    """The sensor-noise generator for ``params.seed`` (owned by the caller, one per run)."""
    return NoiseGenerator(params.seed)


def resistance(params: LabPlantParams, dT: float) -> float:
    """R(dT) = R0 (1 + alpha_R dT) [ohm] for a temperature rise ``dT`` [K]."""
    return params.R0 * (1.0 + params.alpha_R * dT)


def heat_transfer(params: LabPlantParams, dT: float, wind: float) -> float:
    """h(dT, wind) [W/(m^2 K)] for a temperature rise ``dT`` [K] and wind speed ``wind`` [m/s]."""
    return params.h0 + params.h_nat * math.sqrt(math.sqrt(abs(dT))) + params.h_wind * math.sqrt(abs(wind))


def mechanical_rate(params: LabPlantParams) -> float:
    """Upper bound d/m + sqrt(k/m) [1/s] of |lambda| of the mechanical modes."""
    return params.d / params.m + math.sqrt(params.k / params.m)


def thermal_rate_bound(params: LabPlantParams) -> float:
    """Upper bound [1/s] of |d(dT')/d(dT)| over the operating range.

    d(dT')/d(dT) = -[u alpha_R / (R0 (1 + alpha_R dT)^2) + Sc (h0 + h_wind sqrt(wind)
    + 1.25 h_nat dT^(1/4))] / Cv, bounded term by term for 0 <= dT <= :data:`DT_RANGE`,
    v^2 <= :data:`U_RANGE` and wind <= :data:`WIND_RANGE` (the mechanics do not feed
    back into the temperature, so this and :func:`mechanical_rate` are the rates of the
    whole state).  Needs valid parameters (|alpha_R| <= 0.002 keeps 1 + alpha_R dT >= 0.5).
    """
    convection = params.Sc * (params.h0 + params.h_wind * math.sqrt(WIND_RANGE)
                              + 1.25 * params.h_nat * math.sqrt(math.sqrt(DT_RANGE)))
    r_min = min(1.0, 1.0 + params.alpha_R * DT_RANGE)
    joule = U_RANGE * abs(params.alpha_R) / (params.R0 * r_min * r_min)
    return (convection + joule) / params.Cv


def substeps(params: LabPlantParams, dt: float) -> int:
    """RK4 sub-steps per step ``dt`` [s] keeping h |lambda| <= 0.25 for the mechanical and thermal rates."""
    rate = max(mechanical_rate(params), thermal_rate_bound(params))
    return max(1, math.ceil(dt * rate / _RK4_RATE_STEP))


def initial_state(params: LabPlantParams, rng: NoiseGenerator) -> LabState:
    """At rest at ambient temperature; draws the first noise sample from ``rng``."""
    return LabState(0.0, 0.0, 0.0, rng.gauss(params.sigma))


def lab_output(params: LabPlantParams, state: LabState) -> LabOutput:
    """Outputs at the current sample (state only: no direct feedthrough)."""
    return LabOutput(state.y + state.noise, state.y, params.T_amb + state.dT)


def lab_update(
    params: LabPlantParams, state: LabState, v: float, load: float, wind: float, dt: float,
    rng: NoiseGenerator, n_sub: int | None = None,
) -> LabState:
    """State at the next sample, inputs held over the step.

    Parameters
    ----------
    params : LabPlantParams
    state : LabState
    v : float
        Applied voltage [V].
    load : float
        Extra load force [N] on top of the nominal weight (positive stretches).
    wind : float
        Wind speed [m/s].
    dt : float
        Step [s].
    rng : NoiseGenerator
        Noise generator from :func:`make_rng`; one ``gauss`` is drawn per call.
    n_sub : int, optional
        RK4 sub-steps (default :func:`substeps`).
    """
    n = n_sub or substeps(params, dt)
    h = dt / n
    u = v * v
    Cv, R0, aR, Sc = params.Cv, params.R0, params.alpha_R, params.Sc
    hw = params.h0 + params.h_wind * math.sqrt(abs(wind))
    hn = params.h_nat
    inv_m, d, k = 1.0 / params.m, params.d, params.k
    force = 1000.0 * load
    c1000 = 1000.0 * params.c
    y_max = params.y_max
    T, y, w = state.dT, state.y, state.y_dot

    def f_T(T):
        return (u / (R0 * (1.0 + aR * T)) - (hw + hn * math.sqrt(math.sqrt(abs(T)))) * Sc * T) / Cv

    def f_w(T, y, w):
        return (c1000 * T - force - d * w - k * y) * inv_m

    half = 0.5 * h
    for _ in range(n):
        kT1 = f_T(T)
        ky1, kw1 = w, f_w(T, y, w)
        T2, y2, w2 = T + half * kT1, y + half * ky1, w + half * kw1
        kT2 = f_T(T2)
        ky2, kw2 = w2, f_w(T2, y2, w2)
        T3, y3, w3 = T + half * kT2, y + half * ky2, w + half * kw2
        kT3 = f_T(T3)
        ky3, kw3 = w3, f_w(T3, y3, w3)
        T4, y4, w4 = T + h * kT3, y + h * ky3, w + h * kw3
        kT4 = f_T(T4)
        ky4, kw4 = w4, f_w(T4, y4, w4)
        sixth = h / 6.0
        T += sixth * (kT1 + 2.0 * (kT2 + kT3) + kT4)
        y += sixth * (ky1 + 2.0 * (ky2 + ky3) + ky4)
        w += sixth * (kw1 + 2.0 * (kw2 + kw3) + kw4)
        if y >= y_max:
            y = y_max
            if w > 0.0:
                w = 0.0
    return LabState(T, y, w, rng.gauss(params.sigma))


def equilibrium(params: LabPlantParams, v: float, wind: float = 0.0, load: float = 0.0) -> tuple[float, float]:
    """Steady temperature rise [K] and true displacement [%] for constant v [V], wind [m/s], load [N].

    Solves v^2 / R(dT) = h(dT, wind) Sc dT by bisection (the left side falls
    or barely rises with dT, the right side rises faster: one root).  The
    displacement is clamped at y_max.
    """
    u = v * v

    def excess(dT):
        return u / resistance(params, dT) - heat_transfer(params, dT, wind) * params.Sc * dT

    lo, hi = 0.0, 1.0
    while excess(hi) > 0.0:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if excess(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    dT = 0.5 * (lo + hi)
    y = (1000.0 * (params.c * dT - load)) / params.k
    return dT, min(y, params.y_max)


def thermal_rate(params: LabPlantParams, v: float, wind: float = 0.0) -> float:
    """Linearised cooling rate lambda_th [1/s] at the equilibrium for v [V] and wind [m/s].

    lambda_th = -d(dT')/d(dT) = [Sc (h + 0.25 h_nat dT^(1/4)) + u R0 alpha_R / R^2] / Cv.
    """
    dT, _ = equilibrium(params, v, wind)
    R = resistance(params, dT)
    dloss = params.Sc * (heat_transfer(params, dT, wind) + 0.25 * params.h_nat * math.sqrt(math.sqrt(dT)))
    return (dloss + v * v * params.R0 * params.alpha_R / (R * R)) / params.Cv


def linearize(
    params: LabPlantParams, v: float, wind: float = 0.0, load: float = 0.0,
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Small-signal transfer function from u = v^2 [V^2] to y [%] at an equilibrium.

    Parameters
    ----------
    params : LabPlantParams
    v : float
        Operating-point voltage [V].
    wind : float
        Operating-point wind speed [m/s].
    load : float
        Operating-point extra load [N].

    Returns
    -------
    num, den : tuple of float
        G(s) = b0 / (s^3 + a2 s^2 + a1 s + a0), descending powers, ``den`` monic.

    Raises
    ------
    ValueError
        If the equilibrium lies at the coil-contact limit (no small-signal response).
    """
    dT, y = equilibrium(params, v, wind, load)
    if y >= params.y_max:
        raise ValueError(f"v = {v!r} V puts the equilibrium at the coil-contact limit y_max = {params.y_max!r} %")
    lam = thermal_rate(params, v, wind)
    dm, km = params.d / params.m, params.k / params.m
    b0 = 1000.0 * params.c / (params.m * resistance(params, dT) * params.Cv)
    return (b0,), (1.0, dm + lam, km + dm * lam, km * lam)


def params_from_preset(name_or_path: str, table: str = "lab_plant") -> LabPlantParams:
    """:class:`LabPlantParams` from a preset table; keys that are not fields (``v_op`` ...) are ignored."""
    from dataclasses import fields

    from tcpa_fmi.presets import load_preset

    values = load_preset(name_or_path, table)
    names = {f.name for f in fields(LabPlantParams)}
    return LabPlantParams(**{key: value for key, value in values.items() if key in names})
