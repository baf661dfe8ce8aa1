"""Frequency response analysis as a frequency response analyser does it (thesis 2.2.3, SPEC ``ch2_fra``).

The excitation is v(t) = A sin(2 pi f t) + V_off (eq. 3).  After ``settle_periods``
whole periods the analyser correlates both channels with sin and cos at f over
``measure_periods`` whole periods (mean removed over the window, so the large DC
level leaks nothing into the correlation even when the window is a fraction of a
sample off whole periods):

    X = (2j / N) sum_k x_k exp(-j 2 pi f t_k)   ->   x ~ |X| sin(2 pi f t + arg X),

and H = Y / V: gain |H| (of y relative to the sine, [%/V]) and phase arg H [deg].

**What the gain is for the Hammerstein plant.**  y = G[(V_off + A sin wt)^2]
= G[V_off^2 + A^2/2 + 2 V_off A sin wt - (A^2/2) cos 2wt]: the first harmonic of y
is 2 V_off A |G(jw)| sin(wt + arg G(jw)), so the measured gain is 2 V_off |G(jw)|
and the phase arg G(jw).  The second harmonic at 2f is orthogonal to sin/cos at
f over whole periods and does not enter.  Dividing the gain by 2 V_off (thesis
eq. 11, Fig. 11: :func:`normalised_gain_db`) makes curves of different offsets
overlap.  The input is held over each 1 ms sample (ZOH), so H includes the hold's
half-sample lag, -180 f dt degrees (0.18 deg at 1 Hz).

**Coherence.**  The standard magnitude-squared coherence, Welch's estimate with
a rectangular window and one period per segment, evaluated at f:
gamma^2 = |sum_m V_m^* Y_m|^2 / (sum_m |V_m|^2 sum_m |Y_m|^2), with V_m, Y_m the
correlations above over period m.  It is computed from the same correlation
rather than by :func:`scipy.signal.coherence` because that needs an FFT bin
exactly at f, i.e. a whole number of samples per period, which log-spaced
frequencies at 1 ms do not give; the off-bin leakage of the large DC and 2f
components would bias it.  With a periodic input it is 1 minus the relative
period-to-period scatter of Y_m: noise, drift (an unsettled transient) and
non-periodic behaviour lower it.  Its bias is about 1/M for M periods, so
:func:`periods_for` measures at least 3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Thermal time constant of the nominal plant ch3_3_standing, 1 / 0.1399 1/s [s].
NOMINAL_TIME_CONSTANT = 1.0 / 0.1399


@dataclass(frozen=True)
class FrequencyPoint:
    """One analysed frequency.

    Attributes
    ----------
    frequency : float
        f [Hz].
    gain : float
        |Y / V| [%/V].
    gain_db : float
        20 log10(gain) [dB].
    phase_deg : float
        arg(Y / V) in (-180, 180] [deg].
    coherence : float
        Magnitude-squared coherence at f, 0..1.
    offset : float
        V_off [V] of the excitation (for :func:`normalised_gain_db`).
    """

    frequency: float
    gain: float
    gain_db: float
    phase_deg: float
    coherence: float
    offset: float

    @property
    def normalised_gain_db(self) -> float:
        """Gain divided by 2 V_off [dB re 1 %/V^2]: |G(j 2 pi f)| for the Hammerstein plant."""
        return normalised_gain_db(self.gain, self.offset)


def normalised_gain_db(gain: float, offset: float) -> float:
    """20 log10(gain / (2 V_off)) [dB]: thesis eq. 11 applied to a measured gain [%/V]."""
    return 20.0 * math.log10(gain / (2.0 * offset))


def excitation_frequencies(f_min: float = 0.01, f_max: float = 1.0, n: int = 21) -> np.ndarray:
    """``n`` log-spaced frequencies [Hz] from ``f_min`` to ``f_max`` (thesis 2.3: 21 in 0.01..1 Hz)."""
    if not 0.0 < f_min < f_max or n < 2:
        raise ValueError(f"need 0 < f_min < f_max and n >= 2, got {float(f_min):g}, {float(f_max):g}, {n}")
    return np.logspace(math.log10(f_min), math.log10(f_max), n)


def periods_for(
    f: float,
    time_constant: float = NOMINAL_TIME_CONSTANT,
    settle_time_constants: float = 8.0,
    min_measure_periods: int = 3,
    min_measure_time: float = 20.0,
) -> tuple[int, int]:
    """Numbers of settling and measured periods at ``f`` [Hz].

    Settling: whole periods covering at least ``settle_time_constants`` (8)
    thermal time constants [s], at least one: the start-up transient from rest
    decays as exp(-t / tau) and starts at the DC level (V_off^2 + A^2/2) G(0),
    up to 40 times the first harmonic at 1 Hz; after 8 tau it is 3e-4 of that
    and, correlated over the window, well below 0.01 dB.  Measuring: at least
    ``min_measure_periods`` (3, SPEC ``ch2_fra``, and enough segments for the
    coherence) and at least ``min_measure_time`` [s] (20 s) so that at high f,
    where periods are cheap, measurement noise is averaged over many samples.
    """
    settle = max(1, math.ceil(settle_time_constants * time_constant * f))
    measure = max(min_measure_periods, math.ceil(min_measure_time * f))
    return settle, measure


def excitation(f: float, amplitude: float, offset: float, settle_periods: int, measure_periods: int,
               dt: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
    """Sample times [s] and voltage v = A sin(2 pi f t) + V_off [V] for one frequency's run."""
    duration = (settle_periods + measure_periods) / f
    t = np.arange(int(math.ceil(duration / dt)) + 1) * dt
    return t, amplitude * np.sin(2.0 * math.pi * f * t) + offset


def _coefficient(x: np.ndarray, cos: np.ndarray, sin: np.ndarray) -> complex:
    """(2j / N) sum_k (x_k - mean x) exp(-j w t_k), given cos(w t_k) and sin(w t_k).

    Summed by NumPy (pairwise), not by a BLAS dot product, whose sum depends on its number of threads.
    """
    centred = x - x.mean()
    return 2j / len(x) * complex(np.sum(centred * cos), -np.sum(centred * sin))


def analyse(t, v, y, f: float, amplitude: float, offset: float, settle_periods: int,
            measure_periods: int) -> FrequencyPoint:
    """Gain, phase and coherence of y relative to the sine in v at ``f``.

    Parameters
    ----------
    t : array_like
        Uniform sample times [s], starting at the start of the excitation (phase reference).
    v : array_like
        Applied voltage [V], A sin(2 pi f t) + V_off.
    y : array_like
        Measured contraction [%].
    f : float
        Excitation frequency [Hz].
    amplitude : float
        A [V]; checked against the measured first harmonic of v.
    offset : float
        V_off [V], kept for the normalised gain.
    settle_periods, measure_periods : int
        Whole periods skipped, then analysed (measure_periods >= 2 for the coherence).

    Returns
    -------
    FrequencyPoint

    Raises
    ------
    ValueError
        If the record is too short, measure_periods < 2, or v has no component at f
        of the stated amplitude (within 2 %).
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    y = np.asarray(y, dtype=float)
    if not (t.shape == v.shape == y.shape) or t.ndim != 1 or t.size < 2:
        raise ValueError("t, v and y must be 1-D arrays of equal length >= 2")
    if measure_periods < 2 or settle_periods < 0:
        raise ValueError(f"need measure_periods >= 2 and settle_periods >= 0, got {measure_periods}, {settle_periods}")
    dt = float((t[-1] - t[0]) / (t.size - 1))
    start = int(round(settle_periods / (f * dt)))
    length = int(round(measure_periods / (f * dt)))
    if start + length > t.size:
        raise ValueError(
            f"record of {t[-1] - t[0]:.3f} s is too short for {settle_periods} + {measure_periods} periods "
            f"at {float(f):g} Hz"
        )
    window = slice(start, start + length)
    v, y = v[window], y[window]
    phase = (2.0 * math.pi * f) * t[window]
    cos, sin = np.cos(phase), np.sin(phase)  # once: the periods' and the window's correlations share them
    edges = [int(round(m * length / measure_periods)) for m in range(measure_periods + 1)]
    periods = [slice(a, b) for a, b in zip(edges[:-1], edges[1:])]
    v_m = np.array([_coefficient(v[p], cos[p], sin[p]) for p in periods])
    y_m = np.array([_coefficient(y[p], cos[p], sin[p]) for p in periods])
    v1 = _coefficient(v, cos, sin)
    y1 = _coefficient(y, cos, sin)
    if abs(abs(v1) - amplitude) > 0.02 * amplitude:
        raise ValueError(f"v has a first harmonic of {abs(v1):.4g} V at {float(f):g} Hz, "
                         f"not the stated amplitude {float(amplitude):g} V")
    h = y1 / v1
    coherence = abs(np.sum(np.conj(v_m) * y_m)) ** 2 / (np.sum(np.abs(v_m) ** 2) * np.sum(np.abs(y_m) ** 2))
    gain = abs(h)
    return FrequencyPoint(
        frequency=float(f),
        gain=float(gain),
        gain_db=float(20.0 * math.log10(gain)) if gain > 0 else -math.inf,
        phase_deg=float(np.degrees(np.angle(h))),
        coherence=float(coherence),
        offset=float(offset),
    )
