"""Margins of the sampled loop (python-control).

The loop is broken at the plant input.  The plant u -> y is the model G(s)
(the controller's v = sqrt(u) and the TCPA's u = v^2 cancel), sampled with a
zero-order hold at the controller's Ts; the controller is its discrete form as
the FMU computes it (:mod:`tcpa_fmi.controllers`):

- PI, PI-AW (linear, unsaturated): C(z) = Kp + Ki Ts/(z - 1) (forward-Euler integral);
- PI + DOB: u = C (r - y) - [Q G_n^-1] y + [Q] u, i.e. the feedback
  K(z) = (C + [Q G_n^-1]) / (1 - [Q]), both filters ZOH-discretised;
- IMC: K(z) = [G_C] / (1 - [G_C][G_D]), both ZOH-discretised;
- 2-DOF PID (feedback part on y): K(z) = Kp + Ki Ts/(z - 1) + [Kd s/(Tf s + 1)].

L = K G, S = 1/(1 + L), K S (measurement noise -> u).  The keys of
:class:`LoopMargins` are those of ``design.json``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass

import control as ct
import numpy as np

from tcpa_fmi.orchestration.controller_design.methods import TS, ControllerDesign
from tcpa_fmi.synthesis import imc as imc_math
from tcpa_fmi.synthesis import pole_placement


@dataclass(frozen=True)
class LoopMargins:
    """Margins of the sampled loop L = K G.

    Attributes
    ----------
    gain_margin_db : float
        Gain margin [dB] (inf if the phase never crosses -180 deg).
    phase_margin_deg : float
        Phase margin [deg].
    delay_margin_s : float
        Extra loop delay [s] that the phase margin absorbs at the crossover.
    ms : float
        Peak |S| over [0, pi/Ts].
    max_ks : float
        Peak |K S| [V^2/%] (V/% for pid2dof): the gain from measurement noise to u.
    crossover_rad_s : float
        Gain crossover frequency [rad/s].
    closed_loop_poles : list of [re, im]
        Poles of the sampled closed loop mapped to s = ln(z)/Ts [1/s].
    stable : bool
        Every discrete closed-loop pole inside the unit circle.
    """

    gain_margin_db: float
    phase_margin_deg: float
    delay_margin_s: float
    ms: float
    max_ks: float
    crossover_rad_s: float
    closed_loop_poles: list
    stable: bool

    def as_dict(self) -> dict:
        return asdict(self)


def _zoh(num, den, Ts: float) -> ct.StateSpace:
    return ct.c2d(ct.ss(ct.tf(list(num), list(den))), Ts, method="zoh")


def _integrator(Ts: float) -> ct.StateSpace:
    return ct.ss(ct.tf([Ts], [1.0, -1.0], Ts))


def _one_minus_inverse(g: ct.StateSpace) -> ct.StateSpace:
    """1/(1 - g) as a state-space feedback (no polynomial cancellation)."""
    return ct.feedback(ct.ss([], [], [], [[1.0]], g.dt), g, sign=1)


def sampled_controller(design: ControllerDesign, Ts: float = TS) -> ct.StateSpace:
    """The feedback controller K(z) from y (negated) to u, see the module docstring."""
    p = design.params
    if design.kind in ("pi", "pi-aw"):
        return p["Kp"] + p["Ki"] * _integrator(Ts)
    if design.kind == "dob":
        c = p["Kp"] + p["Ki"] * _integrator(Ts)
        q_ginv = _zoh([1.0, p["a"]], [p["b"] * p["Tc"], p["b"]], Ts)
        q = _zoh([1.0], [p["Tc"], 1.0], Ts)
        return (c + q_ginv) * _one_minus_inverse(q)
    if design.kind == "imc":
        order = 3 if p["a2"] != 0 else 2 if p["a1"] != 0 else 1
        d = imc_math.design_imc((p["b0"],), (1.0,) + (p["a2"], p["a1"], p["a0"])[3 - order:], p["lambda"])
        g_c = _zoh(d.controller_num, d.controller_den, Ts)
        g_d = _zoh(d.plant_num, d.plant_den, Ts)
        return ct.feedback(g_c, g_d, sign=1)
    model = pole_placement.OpenLoopModel(b0=p["b0"], a1=p["a1"], a0=p["a0"])
    poles = [complex(p[f"p{i}_re"], p[f"p{i}_im"]) for i in (1, 2, 3)]
    g = pole_placement.pid_gains(model, poles)
    return g.Kp + g.Ki * _integrator(Ts) + _zoh([g.Kd, 0.0], [p["Tf"], 1.0], Ts)


def sampled_plant(design: ControllerDesign, Ts: float = TS, num=None, den=None) -> ct.StateSpace:
    """G(z): the plant model (or ``num/den``) with a zero-order hold at ``Ts``."""
    return _zoh(design.plant.num if num is None else num, design.plant.den if den is None else den, Ts)


def loop_margins(design: ControllerDesign, Ts: float = TS, num=None, den=None) -> LoopMargins:
    """Margins of K(z) G(z); ``num``/``den`` replace the design's plant (robust mode, mismatch)."""
    k = sampled_controller(design, Ts)
    g = sampled_plant(design, Ts, num, den)
    loop = k * g
    omega = np.logspace(-4, math.log10(math.pi / Ts), 4000)
    with warnings.catch_warnings():  # margins of the sampled frequency response on a dense grid up to Nyquist
        warnings.simplefilter("ignore", UserWarning)
        gm, pm, _, _, wgc, _ = ct.stability_margins(ct.frd(loop, omega))
    l_resp = np.squeeze(loop(np.exp(1j * omega * Ts)))
    k_resp = np.squeeze(k(np.exp(1j * omega * Ts)))
    s_resp = 1.0 / (1.0 + l_resp)
    closed = ct.feedback(loop, 1)
    z_poles = np.asarray(closed.poles(), dtype=complex)
    s_poles = np.log(z_poles) / Ts
    pm_deg = float(pm)
    delay = math.radians(pm_deg) / wgc if (np.isfinite(wgc) and wgc > 0 and np.isfinite(pm_deg)) else math.inf
    gm_db = 20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else math.inf
    order = np.argsort(np.abs(s_poles.real))
    return LoopMargins(
        gain_margin_db=float(gm_db), phase_margin_deg=pm_deg, delay_margin_s=float(delay),
        ms=float(np.max(np.abs(s_resp))), max_ks=float(np.max(np.abs(k_resp * s_resp))),
        crossover_rad_s=float(wgc), closed_loop_poles=[[float(p.real), float(p.imag)] for p in s_poles[order]],
        stable=bool(np.all(np.abs(z_poles) < 1.0)),
    )


def frequency_responses(design: ControllerDesign, Ts: float = TS) -> dict[str, np.ndarray]:
    """omega [rad/s] and L, S, T, K S on it (for the figures)."""
    k = sampled_controller(design, Ts)
    g = sampled_plant(design, Ts)
    omega = np.logspace(-3, math.log10(math.pi / Ts), 800)
    z = np.exp(1j * omega * Ts)
    l_resp = np.squeeze((k * g)(z))
    s_resp = 1.0 / (1.0 + l_resp)
    return {"omega": omega, "L": l_resp, "S": s_resp, "T": 1.0 - s_resp, "KS": np.squeeze(k(z)) * s_resp}
