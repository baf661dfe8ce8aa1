"""Figures draw decimated lines that keep every extreme."""

from __future__ import annotations

import numpy as np

from orchestration.plots import MAX_POINTS, envelope


def test_envelope_keeps_the_extremes_of_a_long_line_in_time_order():
    t = np.arange(90_001) * 0.001
    y = np.sin(t)
    y[45_123] = 7.0   # a one-sample spike
    y[60_000] = -3.0
    td, yd = envelope(t, y)
    assert len(td) <= MAX_POINTS
    assert yd.max() == 7.0 and yd.min() == -3.0
    assert td[np.argmax(yd)] == t[45_123]
    assert np.all(np.diff(td) >= 0)


def test_envelope_leaves_a_short_line_alone():
    t = np.linspace(0.0, 1.0, 101)
    td, yd = envelope(t, t ** 2)
    assert td is t and np.array_equal(yd, t ** 2)
