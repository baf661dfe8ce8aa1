"""Tracking metrics on synthetic signals with known answers (SPEC 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tcpa_fmi import metrics

DT = 1e-4
T0 = 1.0


def first_order(a: float, amplitude: float = 2.0, stop: float = 10.0):
    t = np.arange(0.0, stop + DT / 2, DT)
    r = np.where(t >= T0, amplitude, 0.0)
    y = np.where(t >= T0, amplitude * (1 - np.exp(-a * (t - T0))), 0.0)
    return t, y, r


def second_order(zeta: float, wn: float, amplitude: float = 3.0, stop: float = 20.0):
    t = np.arange(0.0, stop + DT / 2, DT)
    tau = np.clip(t - T0, 0.0, None)
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    y = amplitude * (1 - np.exp(-zeta * wn * tau) * np.sin(wd * tau + phi) / math.sqrt(1 - zeta**2))
    r = np.where(t >= T0, amplitude, 0.0)
    return t, y, r


@pytest.mark.parametrize("a", [0.5, 2.0, 5.0], ids=["a0.5", "a2", "a5"])
def test_first_order_rise_time_is_ln9_over_a(a):
    t, y, r = first_order(a, stop=T0 + 12.0 / a)
    assert metrics.rise_time_s(t, y, r) == pytest.approx(math.log(9) / a, abs=1e-6)


@pytest.mark.parametrize("a", [0.5, 2.0], ids=["a0.5", "a2"])
def test_first_order_settling_time_is_ln10_over_a(a):
    t, y, r = first_order(a, stop=T0 + 12.0 / a)
    ts = metrics.settling_time_s(t, y, r)
    assert math.log(10) / a <= ts <= math.log(10) / a + 1.5 * DT


def test_first_order_has_no_overshoot():
    t, y, r = first_order(2.0)
    assert metrics.overshoot_pct(t, y, r) == 0.0


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7], ids=["zeta0.2", "zeta0.5", "zeta0.7"])
def test_second_order_overshoot(zeta):
    t, y, r = second_order(zeta, wn=3.0)
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert metrics.overshoot_pct(t, y, r) == pytest.approx(expected, rel=1e-6)


def test_downward_step_overshoot_is_excursion_below_target():
    t, y, r = second_order(0.5, wn=3.0)
    expected = 100 * math.exp(-0.5 * math.pi / math.sqrt(1 - 0.25))
    assert metrics.overshoot_pct(t, 5.0 - y, 5.0 - r) == pytest.approx(expected, rel=1e-6)


def test_second_order_settling_time_uses_last_exit_from_band():
    zeta, wn = 0.2, 3.0
    t, y, r = second_order(zeta, wn)
    band = 0.1 * 3.0
    outside = np.flatnonzero(np.abs(y - r) > band)
    expected = t[outside[-1] + 1] - T0
    assert metrics.settling_time_s(t, y, r) == pytest.approx(expected, abs=1e-12)
    # the envelope bound: exp(-zeta wn ts)/sqrt(1-zeta^2) <= 0.1
    envelope = -math.log(0.1 * math.sqrt(1 - zeta**2)) / (zeta * wn)
    assert metrics.settling_time_s(t, y, r) <= envelope + DT


def test_settling_time_nan_when_never_settled():
    t, y, r = first_order(0.01, stop=5.0)
    assert math.isnan(metrics.settling_time_s(t, y, r))
    assert math.isnan(metrics.rise_time_s(t, y, r))


def test_rmse_and_max_error_of_known_errors():
    t = np.arange(0.0, 10.0, DT)
    r = np.full_like(t, 2.0)
    y_const = r - 0.3
    assert metrics.rmse(t, y_const, r) == pytest.approx(0.3, rel=1e-12)
    assert metrics.max_error(t, y_const, r) == pytest.approx(0.3, rel=1e-12)
    y_sine = r - 0.5 * np.sin(2 * np.pi * 1.0 * t)  # whole number of periods
    assert metrics.rmse(t, y_sine, r) == pytest.approx(0.5 / math.sqrt(2), rel=1e-9)
    assert metrics.max_error(t, y_sine, r) == pytest.approx(0.5, rel=1e-6)
    y_spike = r.copy()
    y_spike[1234] += 0.8
    assert metrics.max_error(t, y_spike, r) == pytest.approx(0.8)
    assert metrics.rmse(t, y_spike, r) == pytest.approx(0.8 / math.sqrt(len(t)))


def test_window_helpers():
    t, y, r = first_order(2.0)
    assert metrics.minimum(t, y, r) == 0.0
    assert metrics.maximum(t, y, r) == pytest.approx(y.max())
    assert metrics.steady_state_error(t, y, r) == pytest.approx(2.0 * math.exp(-2.0 * 9.0), rel=1e-6)


def test_standard_metrics_are_registered():
    assert set(metrics.STANDARD) == {"overshoot_pct", "rmse", "rise_time_s", "settling_time_s", "max_error"}
    assert all(name in metrics.METRICS for name in metrics.STANDARD)


@pytest.mark.parametrize("signals", [
    lambda: second_order(0.3, wn=3.0),
    lambda: first_order(0.05, stop=60.0),  # 90 % at 47 s: found past the first prefixes searched
    lambda: tuple(5.0 - x if i else x for i, x in enumerate(second_order(0.5, wn=3.0))),  # downward step
    lambda: first_order(0.01, stop=5.0),  # never settles: NaN
], ids=["second-order", "slow-first-order", "downward", "unsettled"])
def test_window_metrics_equal_each_metric_on_its_own(signals):
    t, y, r = signals()
    together = metrics.window_metrics(list(metrics.METRICS), t, y, r)
    np.testing.assert_array_equal(together, [float(f(t, y, r)) for f in metrics.METRICS.values()])
    assert metrics.find_step(t, y, r).start == pytest.approx(T0)


def test_window_metrics_in_a_reused_scratch_equal_those_in_new_arrays():
    scratch = metrics.Scratch()
    windows = [second_order(0.3, wn=3.0), first_order(2.0, stop=4.0), second_order(0.5, wn=3.0, stop=30.0),
               first_order(0.01, stop=5.0)]  # shorter and longer than the scratch's buffers so far
    for t, y, r in windows:
        in_scratch = metrics.window_metrics(list(metrics.METRICS), t, y, r, scratch)
        np.testing.assert_array_equal(in_scratch, metrics.window_metrics(list(metrics.METRICS), t, y, r))
        np.testing.assert_array_equal(in_scratch, [float(f(t, y, r)) for f in metrics.METRICS.values()])


def test_a_windows_error_arrays_are_written_into_its_scratch():
    scratch = metrics.Scratch()
    t, y, r = second_order(0.3, wn=3.0)
    window = metrics.Window(t, y, r, scratch)
    for name in ("error", "abs_error", "squared_error"):
        assert np.shares_memory(getattr(window, name), scratch.array(name, len(t)))
    np.testing.assert_array_equal(window.squared_error, (r - y) ** 2)
