"""Analytic checks of the Hammerstein TCPA model (SPEC 0, 1.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models import hammerstein
from tcpa_fmi.models.hammerstein import HammersteinParams
from tcpa_fmi.presets import load_preset

H = 0.001


def simulate(params: HammersteinParams, v: np.ndarray, dt: float = H, d: float = 0.0) -> np.ndarray:
    """y at the samples k*dt, k = 0..len(v), for the voltage v[k] held over [k dt, (k+1) dt)."""
    system = hammerstein.discretize(params, dt)
    x = hammerstein.initial_state(params, system)
    y = [system.output(x)]
    for vk in v:
        x = system.step(x, hammerstein.joule_input(float(vk), d))
        y.append(system.output(x))
    return np.array(y)


def preset_params(name: str) -> HammersteinParams:
    values = load_preset(name, "plant")
    values.pop("fit_pct", None)
    return HammersteinParams(**values)


@pytest.mark.parametrize(
    "a0, b0, v",
    [(0.1399, 0.09062, 3.0), (0.3248, 0.07245, 10.0), (5.0, 2.0, 1.5)],
    ids=["standing-air-3V", "forced-air-10V", "fast-pole-1.5V"],
)
def test_first_order_step_matches_closed_form(a0, b0, v):
    params = HammersteinParams(order=1, a0=a0, b0=b0, a1=0.0, a2=0.0)
    n = 5000
    y = simulate(params, np.full(n, v))
    t = np.arange(n + 1) * H
    u = v * v
    expected = (b0 / a0) * (1.0 - np.exp(-a0 * t)) * u
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12 * max(1.0, abs(expected).max()))


@pytest.mark.parametrize("name", ["ch3_2", "ch3_3_standing", "ch3_3_forced", "ch3_4"],
                         ids=["ch3_2", "ch3_3_standing", "ch3_3_forced", "ch3_4"])
def test_preset_dc_gain_is_b0_over_a0_times_v_squared(name):
    params = preset_params(name)
    v = 4.0
    # one step of 2000 s with the input held: exact ZOH, so this is y(2000 s), far past every pole
    y = simulate(params, [v], dt=2000.0)
    expected = params.b0 / params.a0 * v * v
    assert params.dc_gain == pytest.approx(params.b0 / params.a0, rel=1e-15)
    assert y[-1] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("name", ["ch3_2", "ch3_4"], ids=["ch3_2", "ch3_4"])
def test_third_order_step_matches_scipy_continuous_step(name):
    params = preset_params(name)
    v = 2.0
    n = 3000
    y = simulate(params, np.full(n, v))
    t = np.arange(n + 1) * H
    _, g_step = signal.step((np.trim_zeros(np.array(params.numerator), "f"), params.denominator), T=t)
    expected = g_step * v * v
    scale = abs(expected).max()
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("name", ["ch3_2", "ch3_3_standing", "ch3_4"], ids=["ch3_2", "ch3_3_standing", "ch3_4"])
def test_step_size_independence_for_constant_input(name):
    params = preset_params(name)
    v = 5.0
    fine = simulate(params, np.full(1000, v), dt=0.001)[-1]
    medium = simulate(params, np.full(10, v), dt=0.1)[-1]
    coarse = simulate(params, [v], dt=1.0)[-1]
    assert fine != 0.0
    assert medium == pytest.approx(fine, rel=1e-9)
    assert coarse == pytest.approx(fine, rel=1e-9)


@pytest.mark.parametrize("name, y0", [("ch3_2", 3.0), ("ch3_3_standing", 1.5), ("ch3_4", 4.0)],
                         ids=["ch3_2", "ch3_3_standing", "ch3_4"])
def test_y0_starts_at_rest_at_the_equilibrium(name, y0):
    params = preset_params(name)
    params = HammersteinParams(**{**params.__dict__, "y0": y0})
    v_eq = math.sqrt(y0 / params.dc_gain)
    y = simulate(params, np.full(2000, v_eq))
    assert y[0] == pytest.approx(y0, rel=1e-12)
    np.testing.assert_allclose(y, y0, rtol=1e-9)
    # and with no input it leaves the equilibrium (the start is a real state, not a clamp)
    y_off = simulate(params, np.zeros(2000))
    assert y_off[-1] < y0 * 0.999


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"order": 0}, "order"),
        ({"order": 4}, "order"),
        ({"a1": math.nan}, "a1"),
        ({"b0": math.nan}, "b0"),
        ({"a0": math.inf}, "a0"),
        ({"b0": 0.0, "b1": 0.0, "b2": 0.0}, "b0"),
    ],
    ids=["order-0", "order-4", "a1-nan", "b0-nan", "a0-inf", "all-zero-numerator"],
)
def test_invalid_parameters_are_named(changes, name):
    params = HammersteinParams(**changes)
    problems = params.problems()
    assert problems, f"{changes} accepted"
    assert any(name in p for p in problems), problems
    with pytest.raises(ParameterError) as info:
        params.validated()
    assert name in str(info.value)


def test_default_parameters_are_valid():
    assert HammersteinParams().problems() == []
