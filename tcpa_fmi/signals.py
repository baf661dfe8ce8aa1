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

from tcpa_fmi.errors import ParameterError

KINDS = ("step", "pulse", "sine", "composite", "multistep")


def parse_levels(text: str) -> tuple[float, ...]:
    """Parse the ``levels`` string (numbers separated by spaces or commas) of a multistep."""
    parts = text.replace(",", " ").split()
    return tuple(float(p) for p in parts)


@dataclass(frozen=True)
class ReferenceParams:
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

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        found = []
        if self.kind not in KINDS:
            found.append(f"kind = {str(self.kind)!r} must be one of {', '.join(KINDS)}")
        for name in ("offset", "amplitude", "start_time", "period", "duty", "frequency",
                     "phase", "amplitude2", "frequency2", "hold"):
            value = getattr(self, name)
            if not math.isfinite(value):
                found.append(f"{name} = {float(value)} must be finite")
        if found:
            return found
        if self.kind == "pulse":
            if self.period <= 0:
                found.append(f"period = {float(self.period)} must be > 0")
            if not 0 < self.duty < 1:
                found.append(f"duty = {float(self.duty)} must be in (0, 1)")
        if self.kind in ("sine", "composite") and (self.frequency < 0 or self.frequency2 < 0):
            found.append(f"frequency = {float(self.frequency)}, frequency2 = {float(self.frequency2)} must be >= 0")
        if self.kind == "multistep":
            if self.hold <= 0:
                found.append(f"hold = {float(self.hold)} must be > 0")
            try:
                levels = parse_levels(self.levels)
            except ValueError:
                found.append(f"levels = {str(self.levels)!r} must be numbers separated by spaces")
            else:
                if not levels or not all(math.isfinite(x) for x in levels):
                    found.append(f"levels = {str(self.levels)!r} must hold at least one finite number")
        return found

    def validated(self) -> "ReferenceParams":
        """Return self, or raise :class:`ParameterError` listing every problem."""
        found = self.problems()
        if found:
            raise ParameterError(found)
        return self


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
