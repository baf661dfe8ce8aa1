"""Verification of a design: margins of the sampled loop, FMU step responses, targets pass/fail."""

from __future__ import annotations

import math

import numpy as np
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from tcpa_fmi.orchestration.controller_design.margins import LoopMargins, loop_margins
from tcpa_fmi.orchestration.controller_design.methods import ControllerDesign, Targets
from tcpa_fmi.orchestration.controller_design.simulation import STOP_TIME, StepEvaluator, itae_sum, worst

TCPA_AMPLITUDES = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
"""Step heights [%] of SPEC 7."""
RISE_TOLERANCE = 1.02
"""A rise-time target passes up to 2 % above it (the sampled loop against the continuous F)."""


@dataclass(frozen=True)
class TargetCheck:
    """One target of the command line against its measured value.

    Attributes
    ----------
    note : str
        Why it cannot be met, when known.
    name : str
        Target (``overshoot_pct``, ``settling_time_2pct_s``, ``rise_time_s``, ``ms``, ``max_ks``, ``stable``).
    target : float
        Bound given.
    measured : float
        Worst value over the amplitudes (or of the loop).
    passed : bool
    """

    name: str
    target: float
    measured: float
    passed: bool
    note: str = ""


@dataclass(frozen=True)
class Verification:
    """Margins, per-amplitude figures of merit on the FMUs (and the bench), target checks."""

    margins: LoopMargins
    rows: list[dict[str, float]]
    checks: list[TargetCheck]
    bench_rows: list[dict[str, float]] | None = None
    bench: str | None = None

    @property
    def itae(self) -> float:
        """Summed ITAE over the amplitudes [% s^2]."""
        return itae_sum(self.rows)

    @property
    def failed(self) -> list[TargetCheck]:
        return [c for c in self.checks if not c.passed]

    def as_dict(self) -> dict[str, Any]:
        return {"margins": self.margins.as_dict(), "steps": self.rows, "itae_sum": self.itae,
                "targets": [c.__dict__ for c in self.checks],
                **({"bench": self.bench, "bench_steps": self.bench_rows} if self.bench_rows is not None else {})}


def default_amplitudes(design: ControllerDesign) -> tuple[float, ...]:
    """1..6 % when the saturation reaches 6 % / 0.8 (TCPA plants), else six steps up to 80 % of the reach.

    The reach is the static output at the upper saturation limit: G(0) u_max (v_max for pid2dof).
    """
    plant = design.plant
    top = float(design.params.get("v_max", design.params.get("u_max", 100.0)))
    reach = plant.num[-1] / plant.den[-1] * top if plant.den[-1] != 0 else math.inf
    if reach * 0.8 >= TCPA_AMPLITUDES[-1]:
        return TCPA_AMPLITUDES
    return tuple(round(0.8 * reach * k / 6.0, 6) for k in range(1, 7))


def stop_time_for(targets: Targets) -> float:
    """Run length [s]: SPEC 7's 20 s, longer when a settling-time target needs it."""
    if targets.settling_time is not None and math.isfinite(targets.settling_time):
        return max(STOP_TIME, 1.0 + 3.0 * targets.settling_time)
    return STOP_TIME


def saturation_bound(design: ControllerDesign, amplitude: float) -> float:
    """Time [s] the plant needs to reach 98 % of ``amplitude`` at full power (u = u_max from the step on).

    A lower bound of the 2 % settling time of any controller within the saturation; inf if never reached.
    """
    from scipy import signal

    top = float(design.params.get("v_max", design.params.get("u_max", 100.0)))
    slowest = min(abs(p.real) for p in np.roots(design.plant.den)) or 1e-3
    t = np.linspace(0.0, 20.0 / slowest, 20001)
    _, y = signal.step((np.asarray(design.plant.num) * top, design.plant.den), T=t)
    reached = np.flatnonzero(y >= 0.98 * amplitude)
    return float(t[reached[0]]) if reached.size else math.inf


def check_targets(targets: Targets, margins: LoopMargins, rows: list[dict[str, float]]) -> list[TargetCheck]:
    """Every given target, pass/fail, and the loop's stability (always checked)."""
    checks = [TargetCheck("stable", 1.0, 1.0 if margins.stable else 0.0, margins.stable)]
    if targets.overshoot_pct is not None:
        m = worst(rows, "overshoot_pct")
        checks.append(TargetCheck("overshoot_pct", targets.overshoot_pct, m, m <= targets.overshoot_pct + 1e-9))
    if targets.settling_time is not None:
        m = worst(rows, "settling_time_2pct_s")
        checks.append(TargetCheck("settling_time_2pct_s", targets.settling_time, m, m <= targets.settling_time))
    if targets.rise_time is not None:
        m = worst(rows, "rise_time_s")
        checks.append(TargetCheck("rise_time_s", targets.rise_time, m, m <= RISE_TOLERANCE * targets.rise_time))
    if targets.max_ms is not None:
        checks.append(TargetCheck("ms", targets.max_ms, margins.ms, margins.ms <= targets.max_ms))
    if targets.max_ks is not None:
        checks.append(TargetCheck("max_ks", targets.max_ks, margins.max_ks, margins.max_ks <= targets.max_ks))
    return checks


def verify(design: ControllerDesign, amplitudes: tuple[float, ...], fmu_dir: Path,
           evaluator: StepEvaluator | None = None, bench: bool = True) -> Verification:
    """Margins, FMU co-simulation per amplitude (and on the virtual bench for a thesis plant), target checks.

    Parameters
    ----------
    design : ControllerDesign
    amplitudes : tuple of float
        Step heights [%].
    fmu_dir : Path
        Native FMUs.
    evaluator : StepEvaluator, optional
        An open evaluator of this design's structure (reused by the tuner).
    bench : bool
        Also run on the ``lab_*`` bench when the plant is a thesis preset that has one.
    """
    margins = loop_margins(design)
    stop = stop_time_for(design.targets)
    if evaluator is None:
        with StepEvaluator(design, amplitudes, fmu_dir, stop) as ev:
            rows = ev.evaluate(design.params)
    else:
        rows = evaluator.evaluate(design.params)
    bench_name = design.plant.bench if bench and design.kind != "pid2dof" else None
    bench_rows = None
    if bench_name is not None:
        with StepEvaluator(design, amplitudes, fmu_dir, stop, bench=bench_name) as ev:
            bench_rows = ev.evaluate(design.params)
    checks = check_targets(design.targets, margins, rows)
    for i, c in enumerate(checks):
        if c.name == "settling_time_2pct_s" and not c.passed:
            bound = saturation_bound(design, max(amplitudes))
            if bound > c.target:
                checks[i] = replace(c, note=f"the saturation alone needs {bound:.3g} s for the {max(amplitudes):g} % "
                                            "step")
    return Verification(margins, rows, checks, bench_rows, bench_name)
