"""PI and PI with anti-windup (SPEC 2.1; thesis eqs. 13-16)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tcpa_fmi.controllers.pi import PiParams, pi_output, pi_update
from tcpa_fmi.errors import ParameterError

H = 0.001


def run(params: PiParams, r: np.ndarray, y: np.ndarray):
    """Outputs (u_c, u, v) and the integral I at each sample for given r, y sequences."""
    integral = 0.0
    rows, integrals = [], []
    for rk, yk in zip(r, y):
        out = pi_output(params, integral, float(rk), float(yk))
        rows.append(out)
        integrals.append(integral)
        integral = pi_update(params, integral, out, float(rk), float(yk), H)
    return np.array(rows), np.array(integrals)


def test_anti_windup_integral_stays_at_the_limit_while_plain_pi_winds_up():
    n = 20000  # 20 s of a constant large error
    e = 10.0
    r, y = np.full(n, e), np.zeros(n)
    aw = PiParams(anti_windup=True)
    plain = PiParams(anti_windup=False)
    out_aw, i_aw = run(aw, r, y)
    out_pi, i_pi = run(plain, r, y)
    assert np.all(out_aw[:, 1] == aw.u_max) and np.all(out_pi[:, 1] == plain.u_max)
    # plain PI: I = e t exactly (forward Euler of a constant)
    t = np.arange(n) * H
    np.testing.assert_allclose(i_pi, e * t, rtol=1e-9, atol=1e-12)
    assert plain.Ki * i_pi[-1] > 30 * plain.u_max
    # PI-AW: Ki I never exceeds u_max and converges to it (time constant Kp/Ki = 4 s)
    assert np.all(aw.Ki * i_aw <= aw.u_max * (1 + 1e-12))
    assert np.all(np.diff(i_aw) >= 0)
    assert aw.Ki * i_aw[-1] == pytest.approx(aw.u_max * (1 - math.exp(-20.0 * aw.Ki / aw.Kp)), rel=1e-3)
    assert aw.Ki * i_aw[-1] > 0.99 * aw.u_max


@pytest.mark.parametrize("Kp, Ki", [(80.0, 20.0), (25.0, 2.0), (5.0, 0.0)], ids=["ch3_2", "ch3_3", "P-only"])
def test_pi_and_pi_aw_are_equal_while_never_saturated(Kp, Ki):
    n = 5000
    t = np.arange(n) * H
    r = 0.8 + 0.2 * np.sin(2 * np.pi * 0.5 * t)
    y = 0.45 + 0.1 * np.cos(2 * np.pi * 0.3 * t)
    plain, _ = run(PiParams(Kp=Kp, Ki=Ki, anti_windup=False), r, y)
    aw, _ = run(PiParams(Kp=Kp, Ki=Ki, anti_windup=True), r, y)
    u_c = plain[:, 0]
    assert np.all((u_c > 0.0) & (u_c < 100.0)), "test signal must keep u_c inside the limits"
    np.testing.assert_array_equal(plain, aw)


@pytest.mark.parametrize(
    "r, y, expected_u",
    [(10.0, 0.0, 100.0), (0.0, 10.0, 0.0), (1.0, 0.5, 40.0)],
    ids=["above-u_max", "below-u_min", "inside"],
)
def test_saturation_limits(r, y, expected_u):
    params = PiParams(Kp=80.0, Ki=20.0)
    out = pi_output(params, 0.0, r, y)
    assert out.u_c == pytest.approx(80.0 * (r - y))
    assert out.u == pytest.approx(expected_u)
    assert out.v == pytest.approx(math.sqrt(expected_u))


@pytest.mark.parametrize("u_min, u_max", [(5.0, 50.0), (-20.0, 20.0)], ids=["5-50", "symmetric"])
def test_custom_saturation_limits(u_min, u_max):
    params = PiParams(Kp=1.0, Ki=0.0, u_min=u_min, u_max=u_max, sqrt_compensation=False)
    assert pi_output(params, 0.0, 1000.0, 0.0).u == u_max
    assert pi_output(params, 0.0, -1000.0, 0.0).u == u_min


@pytest.mark.parametrize("sqrt_compensation", [True, False], ids=["sqrt", "no-sqrt"])
def test_sqrt_compensation(sqrt_compensation):
    params = PiParams(Kp=80.0, Ki=20.0, sqrt_compensation=sqrt_compensation)
    out = pi_output(params, 0.1, 0.6, 0.2)  # u_c = 80*0.4 + 20*0.1 = 34
    assert out.u == pytest.approx(34.0)
    assert out.v == pytest.approx(math.sqrt(34.0) if sqrt_compensation else 34.0)
    if sqrt_compensation:
        assert out.v * out.v == pytest.approx(out.u, rel=1e-14)


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"u_min": 10.0, "u_max": 10.0}, "u_max"),
        ({"u_min": 50.0, "u_max": 10.0}, "u_max"),
        ({"Kp": -1.0}, "Kp"),
        ({"Ki": -1.0}, "Ki"),
        ({"Kp": 0.0, "anti_windup": True}, "Kp"),
        ({"u_min": -1.0, "sqrt_compensation": True}, "u_min"),
        ({"Kp": math.nan}, "Kp"),
    ],
    ids=["u_max-eq-u_min", "u_max-lt-u_min", "negative-Kp", "negative-Ki", "Kp0-with-AW",
         "negative-u_min-with-sqrt", "Kp-nan"],
)
def test_invalid_parameters_are_rejected_with_the_parameter_named(changes, name):
    params = PiParams(**changes)
    problems = params.problems()
    assert problems and any(name in p for p in problems), problems
    with pytest.raises(ParameterError, match=name):
        params.validated()


@pytest.mark.parametrize(
    "changes",
    [{"Kp": 0.0, "anti_windup": False}, {"u_min": -1.0, "sqrt_compensation": False}],
    ids=["Kp0-without-AW", "negative-u_min-without-sqrt"],
)
def test_valid_edge_parameters_are_accepted(changes):
    assert PiParams(**changes).problems() == []


@pytest.mark.parametrize("ratio, diverges", [(1.9, False), (2.1, True)], ids=["1.9", "2.1"])
def test_saturated_anti_windup_loop_has_the_pole_1_minus_ts_ki_over_kp(ratio, diverges):
    # e = 1e6 keeps u at u_max for 100 samples: I <- I + H (u_max - Ki I)/Kp, pole 1 - H Ki/Kp
    params = PiParams(Kp=80.0, Ki=ratio * 80.0 / H)
    rows, integrals = run(params, np.full(101, 1e6), np.zeros(101))
    assert np.all(rows[:, 1] == params.u_max)
    deviation = np.abs(params.Ki * integrals - params.u_max)
    if diverges:
        assert deviation[-1] > 1e3 * deviation[0]
        assert params.problems(H) and all(f"{n} = " in params.problems(H)[0] for n in ("Ki", "Kp", "Ts"))
    else:
        assert deviation[-1] < 1e-3 * deviation[0]
        assert params.problems(H) == []


def test_anti_windup_loop_check_needs_anti_windup_and_a_valid_sample_time():
    params = PiParams(Ki=1e12)
    assert "Ts Ki/Kp = 12500000.0 must be < 2" in params.problems(H)[0]
    assert params.problems() == []
    assert PiParams(Ki=1e12, anti_windup=False).problems(H) == []
    assert params.problems(math.nan) == [] and params.problems(0.0) == []  # the slave reports a bad Ts
    assert PiParams(Ki=2.0 * 80.0 / H).problems(H)  # on the unit circle: refused
