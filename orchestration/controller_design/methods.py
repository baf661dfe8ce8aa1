"""From a plant and targets to a controller's parameters: one function per controller kind.

The mathematics is :mod:`tcpa_fmi.synthesis` (NumPy only); this module chooses
what to apply, fills the FMU's whole parameter table (the thesis preset's
values for what the design does not set: saturation limits, switches) and
records how every designed value was obtained.  SciPy appears only where a
design needs a simulation of the linear model (the IMC's saturation-free
lambda).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tcpa_fmi.orchestration.controller_design.plant import DesignPlant
from tcpa_fmi.synthesis import imc as imc_math
from tcpa_fmi.synthesis import pole_placement
from tcpa_fmi.synthesis.observer import q_filter_time_constant
from tcpa_fmi.synthesis.pi_placement import (LN50, gains_for_phase_margin, gains_from_poles, poles_for_settling_time,
                                          poles_from_gains)
from tcpa_fmi.synthesis.reduction import first_order
from tcpa_fmi.synthesis.reference_models import imc_lambda, pid_poles
from tcpa_fmi.errors import ParameterError, PresetError
from tcpa_fmi.presets import load_preset

KINDS = ("pi", "pi-aw", "dob", "imc", "pid2dof")
FMU_OF = {"pi": ("PiController", "pi", "ch3_2"), "pi-aw": ("PiController", "pi", "ch3_2"),
          "dob": ("DobPiController", "dob", "ch3_3"), "imc": ("ImcController", "imc", "ch3_4"),
          "pid2dof": ("Pid2Dof", "pid2dof", "ch4_2")}
"""kind -> (FMU, its preset table, the thesis preset whose table fills what the design does not set)."""
TS = 0.001
"""Controller sample time [s] of every controller FMU (SPEC 0)."""
TUNED = {"pi": ("Kp", "Ki"), "pi-aw": ("Kp", "Ki"), "dob": ("Kp", "Ki"), "imc": ("lambda",),
         "pid2dof": ("p1_re", "p1_im", "p3_re")}
"""Parameters ``--tune`` moves, per kind (the Pid2Dof's poles, kept conjugate: p2 = conj(p1))."""


@dataclass(frozen=True)
class Targets:
    """What the user asked for; None where not given.

    Attributes
    ----------
    overshoot_pct : float, optional
        Maximum overshoot at every amplitude [%] (checked, and a ``--tune`` constraint).
    settling_time : float, optional
        Maximum 2 % settling time [s] (sets the PI poles, and is checked).
    rise_time : float, optional
        10-90 % rise time [s] (sets the IMC's lambda, and is checked).
    poles : tuple of complex, optional
        Explicit closed-loop poles [1/s] (2 for the PI kinds, 3 for pid2dof).
    bandwidth, damping : float, optional
        wn [rad/s] and zeta of the pid2dof poles.
    crossover : float, optional
        Gain crossover [rad/s] of a phase-margin PI design.
    phase_margin : float
        Phase margin at ``crossover`` [deg].
    Ts_r : float, optional
        Time constant of the pid2dof reference model [s].
    Tc : float, optional
        DOB Q-filter time constant [s] (default: chosen, see :mod:`tcpa_fmi.synthesis.observer`).
    lam : float, optional
        IMC lambda [s] given directly.
    max_ms, max_ks : float, optional
        Bounds on the peak |S| and the peak |K S| [V^2/%] (``--tune`` constraints, and checked).
    """

    overshoot_pct: float | None = None
    settling_time: float | None = None
    rise_time: float | None = None
    poles: tuple[complex, ...] | None = None
    bandwidth: float | None = None
    damping: float | None = None
    crossover: float | None = None
    phase_margin: float = 60.0
    Ts_r: float | None = None
    Tc: float | None = None
    lam: float | None = None
    max_ms: float | None = None
    max_ks: float | None = None

    def given(self) -> dict[str, Any]:
        """The targets that were given, as plain values (for the ``[design]`` table)."""
        out = {}
        for name, value in self.__dict__.items():
            if value is None or (name == "phase_margin" and self.crossover is None):
                continue
            out[name] = [[p.real, p.imag] for p in value] if name == "poles" else value
        return out


@dataclass(frozen=True)
class ControllerDesign:
    """A designed controller.

    Attributes
    ----------
    kind : str
    fmu : str
        The controller FMU.
    table : str
        Its preset table.
    params : dict
        Every parameter of the table, designed or taken from the thesis preset.
    method : str
        How the designed values were obtained.
    details : dict
        Intermediate results (placed poles, reduced model, gains the FMU computes ...).
    plant : DesignPlant
    targets : Targets
    """

    kind: str
    fmu: str
    table: str
    params: dict[str, Any]
    method: str
    details: dict[str, Any]
    plant: DesignPlant
    targets: Targets = field(default_factory=Targets)

    def with_params(self, **values: Any) -> "ControllerDesign":
        """A copy with some parameters replaced (the tuner's candidates)."""
        return ControllerDesign(self.kind, self.fmu, self.table, {**self.params, **values}, self.method,
                                dict(self.details), self.plant, self.targets)


def _defaults(kind: str) -> dict[str, Any]:
    _, table, preset = FMU_OF[kind]
    return dict(load_preset(preset, table))


def _pi_gains(plant: DesignPlant, targets: Targets) -> tuple[float, float, str, dict[str, Any]]:
    """(Kp, Ki, method, details) of the PI on ``plant`` for ``targets``."""
    if targets.crossover is not None and targets.poles is None:
        gains = gains_for_phase_margin(plant.num, plant.den, targets.crossover, targets.phase_margin)
        method = (f"phase margin {targets.phase_margin:g} deg at the crossover {targets.crossover:g} rad/s "
                  "on the full model (pidtune's rule)")
        return gains.Kp, gains.Ki, method, {}
    model = first_order(plant.num, plant.den)
    details: dict[str, Any] = {"first_order_a": model.a, "first_order_b": model.b, "reduction": model.how}
    if targets.poles is not None:
        poles = tuple(targets.poles)
        how = "the given poles"
    else:
        settling = targets.settling_time if targets.settling_time is not None else LN50 / (4.0 * model.a)
        poles = poles_for_settling_time(model.a, settling)
        how = (f"poles -a = {-model.a:.6g} (the PI zero cancels the plant pole) and -ln(50)/ts = "
               f"{poles[1].real:.6g} for the 2 % settling time ts = {settling:.6g} s"
               + ("" if targets.settling_time is not None else " (default: 4 x faster than the open loop)"))
    gains = gains_from_poles(model.a, model.b, poles)
    details["poles"] = [[p.real, p.imag] for p in poles_from_gains(model.a, model.b, gains)]
    method = f"pole placement on b/(s + a) (thesis 3.3), {how}; model: {model.how}"
    if gains.Kp <= 0 or gains.Ki < 0:
        raise ParameterError([f"poles {', '.join(f'{complex(p):.6g}' for p in poles)}: give Kp = {gains.Kp:.6g}, "
                              f"Ki = {gains.Ki:.6g}; a PI needs Kp > 0, Ki >= 0 (place them left of -a = {-model.a:.6g})"])
    return gains.Kp, gains.Ki, method, details


def design_pi(plant: DesignPlant, targets: Targets, anti_windup: bool) -> ControllerDesign:
    """PiController (kinds ``pi`` and ``pi-aw``)."""
    kind = "pi-aw" if anti_windup else "pi"
    kp, ki, method, details = _pi_gains(plant, targets)
    params = {**_defaults(kind), "Kp": kp, "Ki": ki, "anti_windup": anti_windup}
    return ControllerDesign(kind, "PiController", "pi", params, method, details, plant, targets)


def design_dob(plant: DesignPlant, targets: Targets) -> ControllerDesign:
    """DobPiController: nominal model = the first-order model, Q filter, PI on the nominal model."""
    model = first_order(plant.num, plant.den)
    defaults = _defaults("dob")
    if targets.Tc is not None:
        if not (math.isfinite(targets.Tc) and targets.Tc > 0):
            raise ParameterError([f"Tc = {targets.Tc!r} s must be > 0"])
        tc, tc_how = targets.Tc, "given"
    else:
        tc, tc_how = q_filter_time_constant(model.b, TS, plant.noise_sigma, float(defaults["u_max"]))
    kp, ki, method, details = _pi_gains(DesignPlant(plant.source, plant.table, (model.b,), (1.0, model.a)), targets)
    details.update({"nominal_model": model.how, "Tc_reason": tc_how})
    params = {**defaults, "a": model.a, "b": model.b, "Tc": tc, "Kp": kp, "Ki": ki, "observer": True}
    return ControllerDesign("dob", "DobPiController", "dob", params,
                            f"nominal model b/(s + a) = {model.how}; Q = 1/(Tc s + 1), Tc = {tc:g} s ({tc_how}); "
                            f"PI by {method}", details, plant, targets)


def imc_peak_u(num, den, lam: float, amplitude: float) -> float:
    """Peak of u = G_C r [V^2] for a step of ``amplitude`` [%] on the nominal model (no saturation)."""
    from scipy import signal

    d = imc_math.design_imc(num, den, lam)
    t = np.linspace(0.0, 10.0 * lam + 5.0 / max(1e-9, min(abs(p) for p in np.roots(den))), 4000)
    c_num = np.asarray(d.controller_num) * amplitude
    _, u = signal.step((c_num, d.controller_den), T=t)
    return float(max(np.max(u), c_num[0] / d.controller_den[0]))


def design_imc(plant: DesignPlant, targets: Targets, amplitudes: tuple[float, ...]) -> ControllerDesign:
    """ImcController: the model itself, lambda from the rise time or the saturation."""
    found = imc_math.model_problems(plant.num, plant.den, label=f"{plant.source} [plant]")
    if found:
        raise ParameterError(found)
    if len(plant.num) != 1:
        raise PresetError(f"{plant.source}: [plant] numerator {list(plant.num)} (b1, b2 != 0): "
                          "ImcController holds b0/(s^n + ... + a0), n = 1..3, without numerator zeros")
    defaults = _defaults("imc")
    n = imc_math.relative_degree(plant.num, plant.den)
    u_max = float(defaults["u_max"])
    if targets.lam is not None:
        lam, how = targets.lam, "given"
    elif targets.rise_time is not None:
        lam = imc_lambda(targets.rise_time, n)
        how = f"rise time {targets.rise_time:g} s = {imc_math.rise_time_factor(n):.4g} lambda (F of order {n})"
    else:
        top = max(amplitudes)
        lo, hi = 1e-3, 100.0
        if imc_peak_u(plant.num, plant.den, hi, top) > u_max:
            raise ParameterError([f"{plant.source}: even lambda = {hi:g} s saturates u for a {top:g} % step"])
        for _ in range(60):
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if imc_peak_u(plant.num, plant.den, mid, top) > u_max else (lo, mid)
        lam = hi
        how = f"smallest lambda keeping u = G_C r within u_max = {u_max:g} V^2 for the {top:g} % step (thesis 3.4.3)"
    if not (math.isfinite(lam) and lam > 0):
        raise ParameterError([f"lambda = {lam!r} s must be > 0"])
    den = (0.0,) * (3 - plant.order) + tuple(plant.den[1:])  # (a2, a1, a0); the unused ones 0 select the order
    params = {**defaults, "lambda": lam, "a2": den[0], "a1": den[1], "a0": den[2], "b0": plant.num[0]}
    details = {"rise_time_s": imc_math.rise_time_factor(n) * lam, "filter_order": n}
    return ControllerDesign("imc", "ImcController", "imc", params,
                            f"IMC on the model itself, F = 1/(lambda s + 1)^{n}, lambda = {lam:.6g} s ({how})",
                            details, plant, targets)


def design_pid2dof(plant: DesignPlant, targets: Targets) -> ControllerDesign:
    """Pid2Dof: the model b0/(s^2 + a1 s + a0), poles from the targets, Ts_r."""
    if plant.order != 2 or len(plant.num) != 1:
        raise PresetError(f"{plant.source}: [{plant.table}] is of order {plant.order} with numerator "
                          f"{list(plant.num)}: pid2dof needs b0/(s^2 + a1 s + a0) (table [pid2dof] b0, a1, a0 "
                          "as preset ch4_2, or [plant] with order = 2, b1 = 0)")
    if targets.poles is not None:
        poles, how = tuple(targets.poles), "the given poles"
    elif targets.bandwidth is not None or targets.damping is not None:
        wn = targets.bandwidth if targets.bandwidth is not None else 10.5
        zeta = targets.damping if targets.damping is not None else 1 / math.sqrt(2)
        poles, how = pid_poles(wn, zeta), f"bandwidth {wn:g} rad/s, damping {zeta:g}"
    else:
        poles, how = pole_placement.THESIS_POLES, "the thesis's poles (section 4.2.3)"
    model = pole_placement.OpenLoopModel(b0=plant.num[0], a1=plant.den[1], a0=plant.den[2])
    gains = pole_placement.pid_gains(model, poles)
    ts_r = targets.Ts_r if targets.Ts_r is not None else pole_placement.THESIS_TS_R
    pole_placement.reference_model(ts_r)
    defaults = _defaults("pid2dof")
    fastest = max(abs(complex(p)) for p in poles)
    tf = float(defaults["Tf"]) * 10.5 / fastest
    params = {**defaults, "b0": model.b0, "a1": model.a1, "a0": model.a0, "Ts_r": ts_r, "Tf": tf}
    for i, p in enumerate(poles):
        params[f"p{i + 1}_re"], params[f"p{i + 1}_im"] = complex(p).real, complex(p).imag
    details = {"Kp": gains.Kp, "Ki": gains.Ki, "Kd": gains.Kd, "poles": [[complex(p).real, complex(p).imag] for p in poles]}
    return ControllerDesign("pid2dof", "Pid2Dof", "pid2dof", params,
                            f"pole placement on b0/(s^2 + a1 s + a0) (eqs. 49-51), {how}; G_r = 1/(Ts_r s + 1)^2, "
                            f"Ts_r = {ts_r:g} s; derivative filter Tf = {tf:.4g} s (pole 20 x the fastest placed pole "
                            f"as in preset ch4_2)", details, plant, targets)


def design_controller(kind: str, plant: DesignPlant, targets: Targets,
                      amplitudes: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)) -> ControllerDesign:
    """The method's design of ``kind`` for ``plant`` (see the per-kind functions)."""
    if kind not in KINDS:
        raise ParameterError([f"--controller = {kind!r}: must be one of {', '.join(KINDS)}"])
    if kind in ("pi", "pi-aw"):
        return design_pi(plant, targets, anti_windup=kind == "pi-aw")
    if kind == "dob":
        return design_dob(plant, targets)
    if kind == "imc":
        return design_imc(plant, targets, amplitudes)
    return design_pid2dof(plant, targets)
