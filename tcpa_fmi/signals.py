"""Reference signals r(t) of the thesis experiments (SPEC 3).

Every kind starts from ``offset`` and is held at ``offset`` before ``start_time``;
with tau = t - start_time:

=========  ====================================================================
kind       r(t) for t >= start_time
=========  ====================================================================
step       offset + amplitude
pulse      offset + amplitude while (tau mod period) < duty * period, else offset
           (square wave, high first)
sine       offset + amplitude sin(2 pi frequency tau + phase)
composite  offset + amplitude sin(2 pi frequency tau + phase)
                  + amplitude2 sin(2 pi frequency2 tau)
multistep  levels[floor(tau / hold)], the last level held after the sequence
=========  ====================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tcpa_fmi.bounds import Bound, Check, Checked, Choice

KINDS = ("step", "pulse", "sine", "composite", "multistep")


def parse_levels(text: str) -> tuple[float, ...]:
    """Parse the ``levels`` string (numbers separated by spaces or commas) of a multistep."""
    parts = text.replace(",", " ").split()
    return tuple(float(p) for p in parts)


def _levels_problems(params: "ReferenceParams") -> list[str]:
    try:
        levels = parse_levels(params.levels)
    except ValueError:
        return [f"levels = {str(params.levels)!r} must be numbers separated by spaces"]
    if not levels or not all(math.isfinite(x) for x in levels):
        return [f"levels = {str(params.levels)!r} must hold at least one finite number"]
    return []


def _when(kind: str | tuple[str, ...], *checks: Check) -> tuple[Check, ...]:
    """``checks`` applied only to the signal kinds ``kind``."""
    kinds = (kind,) if isinstance(kind, str) else kind

    def only(check: Check) -> Check:
        test = check.range_problems if isinstance(check, Bound) else check
        return lambda p: test(p) if p.kind in kinds else []

    return tuple(only(c) for c in checks)


@dataclass(frozen=True)
class ReferenceParams(Checked):
    """Parameters of a reference signal (units of the signal, here %, and s).

    Attributes
    ----------
    kind : str
        One of ``step``, ``pulse``, ``sine``, ``composite``, ``multistep``.
    offset : float
        Base value [%].
    amplitude : float
        Step height, pulse height or sine amplitude [%].
    start_time : float
        Time [s] the signal leaves ``offset``.
    period : float
        Pulse period [s], > 0.
    duty : float
        Fraction of the pulse period spent high, in (0, 1).
    frequency : float
        Sine frequency [Hz], >= 0.
    phase : float
        Sine phase [rad].
    amplitude2 : float
        Amplitude of the second sine of ``composite`` [%].
    frequency2 : float
        Frequency of the second sine of ``composite`` [Hz].
    levels : str
        Multistep levels [%], e.g. ``"2 4 6 4 2"``.
    hold : float
        Duration of each multistep level [s], > 0.
    """

    kind: str = "step"
    offset: float = 0.0
    amplitude: float = 1.0
    start_time: float = 1.0
    period: float = 20.0
    duty: float = 0.5
    frequency: float = 0.1
    phase: float = 0.0
    amplitude2: float = 0.0
    frequency2: float = 0.0
    levels: str = "2 4 6 4 2"
    hold: float = 15.0

    bounds = (
        Choice("kind", KINDS, f"one of {', '.join(KINDS)}"),
        *(Bound(name) for name in ("offset", "amplitude", "start_time", "period", "duty", "frequency",
                                   "phase", "amplitude2", "frequency2", "hold")),
        *_when("pulse", Bound("period", "> 0"),
               lambda p: [] if 0 < p.duty < 1 else [f"duty = {float(p.duty)} must be in (0, 1)"]),
        *_when(("sine", "composite"), lambda p: [] if p.frequency >= 0 and p.frequency2 >= 0 else [
            f"frequency = {float(p.frequency)}, frequency2 = {float(p.frequency2)} must be >= 0"]),
        *_when("multistep", Bound("hold", "> 0"), _levels_problems),
    )


def reference_value(params: ReferenceParams, t: float, levels: tuple[float, ...] = ()) -> float:
    """r(t) [%] at time ``t`` [s].

    Parameters
    ----------
    params : ReferenceParams
        Validated parameters.
    t : float
        Time [s].
    levels : tuple of float, optional
        ``parse_levels(params.levels)``, passed in so a per-step caller parses it once.
    """
    tau = t - params.start_time
    if tau < 0:
        return params.offset
    kind = params.kind
    if kind == "step":
        return params.offset + params.amplitude
    if kind == "pulse":
        phase = math.fmod(tau, params.period)
        return params.offset + (params.amplitude if phase < params.duty * params.period else 0.0)
    if kind == "sine":
        return params.offset + params.amplitude * math.sin(2 * math.pi * params.frequency * tau + params.phase)
    if kind == "composite":
        return (params.offset
                + params.amplitude * math.sin(2 * math.pi * params.frequency * tau + params.phase)
                + params.amplitude2 * math.sin(2 * math.pi * params.frequency2 * tau))
    levels = levels or parse_levels(params.levels)
    return levels[min(int(tau // params.hold), len(levels) - 1)]
