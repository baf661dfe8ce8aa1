"""Tracking metrics of SPEC 3, evaluated on sampled signals.

All functions take equally long arrays of time ``t`` [s], output ``y`` and
reference ``r`` (same unit, here %) already cut to the evaluation window.
For step-like metrics the step is read off the reference: it starts at the
first sample where r leaves its initial value (or at the window start when r
is constant), its target is r at the window end and its base is y at the
step start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Step:
    """A step found in a window: start time [s], base and target values."""

    start: float
    base: float
    target: float

    @property
    def height(self) -> float:
        """target - base."""
        return self.target - self.base


def find_step(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> Step:
    """Locate the step of the reference in the window (see the module docstring)."""
    changed = np.flatnonzero(r != r[0])
    k = int(changed[0]) if changed.size else 0
    return Step(start=float(t[k]), base=float(y[k]), target=float(r[-1]))


def overshoot_pct(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Overshoot ratio (max y - A)/A * 100 [%] of the step, A its height; 0 if never above target.

    For a downward step the overshoot is the excursion below the target.
    """
    step = find_step(t, y, r)
    if step.height == 0:
        return math.nan
    after = y[t >= step.start]
    peak = after.max() if step.height > 0 else after.min()
    return max(0.0, (peak - step.target) / step.height * 100.0)


def rmse(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Root-mean-square tracking error sqrt(mean((r - y)^2)) (eq. 31)."""
    return float(np.sqrt(np.mean((r - y) ** 2)))


def max_error(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Maximum absolute tracking error max |r - y|."""
    return float(np.max(np.abs(r - y)))


def rise_time_s(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """10 % -> 90 % rise time [s] of the step response; NaN if 90 % is never reached."""
    step = find_step(t, y, r)
    if step.height == 0:
        return math.nan
    progress = (y - step.base) / step.height
    after = t >= step.start
    t10 = _first_crossing(t[after], progress[after], 0.1)
    t90 = _first_crossing(t[after], progress[after], 0.9)
    return t90 - t10


def settling_time_s(t: np.ndarray, y: np.ndarray, r: np.ndarray, band: float = 0.1) -> float:
    """Time [s] from the step start after which |y - r| stays within ``band`` * |step height|.

    NaN if the response is still outside the band at the window end.
    """
    step = find_step(t, y, r)
    if step.height == 0:
        return math.nan
    outside = np.flatnonzero(np.abs(y - r) > band * abs(step.height))
    outside = outside[t[outside] >= step.start]
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last == len(t) - 1:
        return math.nan
    return float(t[last + 1] - step.start)


def minimum(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Minimum of y in the window."""
    return float(np.min(y))


def maximum(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Maximum of y in the window."""
    return float(np.max(y))


def steady_state_error(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """|r - y| at the window end."""
    return float(abs(r[-1] - y[-1]))


def _first_crossing(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """Time the rising signal x first reaches ``level``, linearly interpolated between samples."""
    above = np.flatnonzero(x >= level)
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    x0, x1 = x[k - 1], x[k]
    return float(t[k - 1] + (level - x0) / (x1 - x0) * (t[k] - t[k - 1]))


METRICS = {
    "overshoot_pct": overshoot_pct,
    "rmse": rmse,
    "rise_time_s": rise_time_s,
    "settling_time_s": settling_time_s,
    "max_error": max_error,
    "minimum": minimum,
    "maximum": maximum,
    "steady_state_error": steady_state_error,
}
"""Metric name -> function(t, y, r); the first five are the standard set of every case."""

STANDARD = ("overshoot_pct", "rmse", "rise_time_s", "settling_time_s", "max_error")
