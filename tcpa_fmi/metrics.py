"""Tracking metrics of SPEC 3, evaluated on sampled signals.

All functions take equally long arrays of time ``t`` [s] (increasing), output
``y`` and reference ``r`` (same unit, here %) already cut to the evaluation
window.  For step-like metrics the step is read off the reference: it starts at
the first sample where r leaves its initial value (or at the window start when
r is constant), its target is r at the window end and its base is y at the step
start.

Each metric is computed on a :class:`Window`, which finds the step and the
error ``r - y`` once for every metric asked of it (:func:`window_metrics`, what
a sweep computes per run); the functions of :data:`METRICS` evaluate one metric
on a window of their own.  Both scan arrays only (no Python loop over
samples): the first sample at or past a level is an ``argmax`` of a boolean
array, the samples from the step start on a slice (``t`` is increasing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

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


class Scratch:
    """Float64 buffers reused by the :class:`Window` objects given it, one window after the other.

    A window's error arrays (``r - y``, its magnitude and its square: as long as the window) are written into
    these instead of arrays allocated per window, which costs a fresh mapping of their pages each time when
    the allocator returns freed memory to the system at once (as dask's workers have it do, with
    ``MALLOC_TRIM_THRESHOLD_``).  The arrays of a window are valid until the next window using the same
    scratch computes its own.
    """

    def __init__(self) -> None:
        self._buffers: dict[str, np.ndarray] = {}

    def array(self, name: str, n: int) -> np.ndarray:
        """The buffer ``name`` as a contiguous float64 array of ``n`` values (grown when shorter)."""
        buffer = self._buffers.get(name)
        if buffer is None or len(buffer) < n:
            buffer = self._buffers[name] = np.empty(n, dtype=np.float64)
        return buffer[:n]


class _lazy:
    """A property computed on first use and then kept in the instance (``functools.cached_property`` without
    its lock, which Python 3.11 takes on every first use: a tenth of a short run's metrics)."""

    def __init__(self, compute: Callable[[Any], Any]):
        self.compute, self.name, self.__doc__ = compute, compute.__name__, compute.__doc__

    def __get__(self, instance: Any, owner: type | None = None) -> Any:
        if instance is None:
            return self
        value = instance.__dict__[self.name] = self.compute(instance)
        return value


class Window:
    """The signals of one evaluation window and what the metrics share, each computed on first use.

    Parameters
    ----------
    t : numpy.ndarray
        Time [s], increasing.
    y, r : numpy.ndarray
        Output and reference, as long as ``t``.
    scratch : Scratch, optional
        Buffers for the error arrays (default: new arrays).
    """

    def __init__(self, t: np.ndarray, y: np.ndarray, r: np.ndarray, scratch: Scratch | None = None):
        self.t, self.y, self.r = t, y, r
        self._scratch = scratch

    def _out(self, name: str) -> np.ndarray | None:
        """Where the array ``name`` is written: a scratch buffer, or None for a new array."""
        if self._scratch is None:
            return None
        return self._scratch.array(name, len(self.r))

    @_lazy
    def step(self) -> Step:
        """The step of the reference (see the module docstring)."""
        r = self.r
        k = _first_true(lambda part: r[part] != r[0], len(r))  # the first change; 0 when r is constant
        return Step(start=float(self.t[k]), base=float(self.y[k]), target=float(r[-1]))

    @_lazy
    def after(self) -> int:
        """Index of the first sample at or after the step start: ``t[after:]`` are those with t >= start."""
        return int(np.searchsorted(self.t, self.step.start, "left"))

    @_lazy
    def error(self) -> np.ndarray:
        """The tracking error r - y."""
        return np.subtract(self.r, self.y, out=self._out("error"))

    @_lazy
    def abs_error(self) -> np.ndarray:
        """|r - y| (= |y - r|)."""
        return np.abs(self.error, out=self._out("abs_error"))

    @_lazy
    def squared_error(self) -> np.ndarray:
        """(r - y)^2."""
        return np.square(self.error, out=self._out("squared_error"))


def find_step(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> Step:
    """Locate the step of the reference in the window (see the module docstring)."""
    return Window(t, y, r).step


def _overshoot_pct(w: Window) -> float:
    step = w.step
    height = step.target - step.base
    if height == 0:
        return math.nan
    after = w.y[w.after:]
    peak = np.maximum.reduce(after) if height > 0 else np.minimum.reduce(after)
    return max(0.0, (peak - step.target) / height * 100.0)


def _rmse(w: Window) -> float:
    squared = w.squared_error
    # numpy.mean's own reduction and division (its float64 sum over the float64 count)
    return math.sqrt(np.add.reduce(squared) / np.intp(len(squared)))


def _max_error(w: Window) -> float:
    return float(np.maximum.reduce(w.abs_error))


def _rise_time_s(w: Window) -> float:
    step = w.step
    height = step.target - step.base
    if height == 0:
        return math.nan
    t, y = w.t[w.after:], w.y[w.after:]
    size = PREFIX
    while True:  # on a growing prefix: 90 % reached in it, both first crossings are in it
        progress = (y[:size] - step.base) / height
        t10 = _first_crossing(t[:size], progress, 0.1)
        t90 = _first_crossing(t[:size], progress, 0.9)
        if not math.isnan(t90) or size >= len(y):
            return t90 - t10
        size *= 8


def _settling_time_s(w: Window, band: float = 0.1) -> float:
    step = w.step
    height = step.target - step.base
    if height == 0:
        return math.nan
    outside = w.abs_error[w.after:] > band * abs(height)
    from_end = int(outside[::-1].argmax())  # 0 also when nothing is outside
    if not outside[len(outside) - 1 - from_end]:
        return 0.0
    last = w.after + len(outside) - 1 - from_end
    if last == len(w.t) - 1:
        return math.nan
    return float(w.t[last + 1] - step.start)


def _minimum(w: Window) -> float:
    return float(np.minimum.reduce(w.y))


def _maximum(w: Window) -> float:
    return float(np.maximum.reduce(w.y))


def _steady_state_error(w: Window) -> float:
    return float(abs(w.r[-1] - w.y[-1]))


def overshoot_pct(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Overshoot ratio (max y - A)/A * 100 [%] of the step, A its height; 0 if never above target.

    For a downward step the overshoot is the excursion below the target.
    """
    return _overshoot_pct(Window(t, y, r))


def rmse(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Root-mean-square tracking error sqrt(mean((r - y)^2)) (eq. 31)."""
    return _rmse(Window(t, y, r))


def max_error(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Maximum absolute tracking error max |r - y|."""
    return _max_error(Window(t, y, r))


def rise_time_s(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """10 % -> 90 % rise time [s] of the step response; NaN if 90 % is never reached."""
    return _rise_time_s(Window(t, y, r))


def settling_time_s(t: np.ndarray, y: np.ndarray, r: np.ndarray, band: float = 0.1) -> float:
    """Time [s] from the step start after which |y - r| stays within ``band`` * |step height|.

    NaN if the response is still outside the band at the window end.
    """
    return _settling_time_s(Window(t, y, r), band)


def minimum(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Minimum of y in the window."""
    return _minimum(Window(t, y, r))


def maximum(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """Maximum of y in the window."""
    return _maximum(Window(t, y, r))


def steady_state_error(t: np.ndarray, y: np.ndarray, r: np.ndarray) -> float:
    """|r - y| at the window end."""
    return _steady_state_error(Window(t, y, r))


PREFIX = 4096
"""Samples a search for a first occurrence scans first; it scans 8 times as many next, until the end."""


def _first_true(condition: Callable[[slice], np.ndarray], n: int) -> int:
    """The first index < ``n`` where ``condition`` (evaluated on growing prefixes) holds; 0 if none."""
    size = PREFIX
    while True:
        found = condition(slice(0, size))
        k = int(found.argmax())
        if found[k]:
            return k
        if size >= n:
            return 0
        size *= 8


def _first_crossing(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """Time the rising signal x first reaches ``level``, linearly interpolated between samples."""
    above = x >= level
    k = int(above.argmax())
    if not above[k]:
        return math.nan
    if k == 0:
        return float(t[0])
    x0, x1 = x[k - 1], x[k]
    return float(t[k - 1] + (level - x0) / (x1 - x0) * (t[k] - t[k - 1]))


METRICS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], float]] = {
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

ON_WINDOW: dict[str, Callable[[Window], float]] = {
    "overshoot_pct": _overshoot_pct,
    "rmse": _rmse,
    "rise_time_s": _rise_time_s,
    "settling_time_s": _settling_time_s,
    "max_error": _max_error,
    "minimum": _minimum,
    "maximum": _maximum,
    "steady_state_error": _steady_state_error,
}
"""Metric name -> the same metric on a :class:`Window` (the metrics of :data:`METRICS`, one definition each)."""

STANDARD = ("overshoot_pct", "rmse", "rise_time_s", "settling_time_s", "max_error")


def window_metrics(kinds: Sequence[str], t: np.ndarray, y: np.ndarray, r: np.ndarray,
                   scratch: Scratch | None = None) -> list[float]:
    """The metrics ``kinds`` (names of :data:`METRICS`) of one window, sharing its step and error (in the
    buffers of ``scratch``, if given)."""
    window = Window(t, y, r, scratch)
    return [float(ON_WINDOW[kind](window)) for kind in kinds]
