"""PI + disturbance observer (SPEC 2.2): estimation, equivalence with PI on the nominal model, robustness."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tcpa_fmi.controllers import dob, pi
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models import hammerstein
from tcpa_fmi.presets import load_preset

DT = 0.001


def plant(preset):
    fields = {f.name for f in dataclasses.fields(hammerstein.HammersteinParams)}
    return hammerstein.HammersteinParams(**{k: v for k, v in load_preset(preset, "plant").items() if k in fields})


STANDING = plant("ch3_3_standing")
FORCED = plant("ch3_3_forced")


def closed_loop(controller, n, r, disturbance=lambda t: 0.0, switch=None, params=None):
    """Run controller ("dob" or "pi") against the Hammerstein plant; return y, d_hat, u arrays.

    switch = (time, plant params) replaces the plant's coefficients at that time.
    """
    params = params or dob.DobParams(**load_preset("ch3_3", "dob"))
    pi_params = pi.PiParams(**load_preset("ch3_3", "pi"))
    system = hammerstein.discretize(STANDING, DT)
    x = system.zero_state()
    filters = dob.discretize(params, DT)
    state = dob.initial_state(filters)
    integral = 0.0
    ys, d_hats, us = [], [], []
    for k in range(n):
        t = k * DT
        if switch and k == round(switch[0] / DT):
            system = hammerstein.discretize(switch[1], DT)
        y = system.output(x)
        if controller == "dob":
            out = dob.dob_output(params, filters, state, r(t), y)
            state = dob.dob_update(params, filters, state, out, r(t), y, DT)
            d_hats.append(out.d_hat)
        else:
            out = pi.pi_output(pi_params, integral, r(t), y)
            integral = pi.pi_update(pi_params, integral, out, r(t), y, DT)
            d_hats.append(0.0)
        ys.append(y)
        us.append(out.u)
        x = system.step(x, hammerstein.joule_input(out.v, disturbance(t)))
    return np.array(ys), np.array(d_hats), np.array(us)


def step(height, at=5.0):
    return lambda t: height if t >= at else 0.0


def test_preset_is_the_thesis_design():
    params = dob.DobParams(**load_preset("ch3_3", "dob"))
    assert (params.a, params.b, params.Tc, params.Kp, params.Ki) == (0.1399, 0.09062, 0.1, 25.0, 2.0)
    assert params == dob.DobParams()


@pytest.mark.parametrize("d", [-3.0, 1.0], ids=["cooling-like", "heating-like"])
def test_estimates_a_constant_input_disturbance(d):
    y, d_hat, _ = closed_loop("dob", 60_000, step(1.0), disturbance=step(d, at=20.0))
    assert abs(d_hat[19_999]) < 1e-4  # nothing to estimate before the disturbance
    assert d_hat[-1] == pytest.approx(d, abs=1e-4)
    assert y[-1] == pytest.approx(1.0, abs=1e-3)


def _deviation(controller):
    """Largest change of y caused by a -3 V^2 input disturbance at 20 s."""
    disturbed, _, _ = closed_loop(controller, 40_000, step(1.0), disturbance=step(-3.0, at=20.0))
    clean, _, _ = closed_loop(controller, 40_000, step(1.0))
    return np.max(np.abs(disturbed - clean))


def test_rejects_the_disturbance_better_than_plain_pi():
    assert _deviation("dob") < 0.25 * _deviation("pi")


def test_matches_plain_pi_on_the_nominal_model():
    y_dob, d_hat, _ = closed_loop("dob", 40_000, step(1.0))
    y_pi, _, _ = closed_loop("pi", 40_000, step(1.0))
    # d_hat is not exactly 0: [Q G^-1]_d treats the sampled y as held, which it is
    # not; the transient (< 0.1 V^2 after a 25 V^2 jump of u) leaves y within
    # 0.2 % of the step of the plain-PI response and decays to nothing.
    assert np.max(np.abs(y_dob - y_pi)) < 2e-3
    assert np.max(np.abs(d_hat)) < 0.1
    assert abs(d_hat[-1]) < 2e-5
    assert abs(y_dob[-1] - y_pi[-1]) < 5e-5


def test_robust_to_the_switch_to_forced_air():
    # SPEC 3 / Figs. 27-28: the environment changes from standing to forced air at 45 s.
    y_dob, _, _ = closed_loop("dob", 90_000, step(3.0), switch=(45.0, FORCED))
    y_pi, _, _ = closed_loop("pi", 90_000, step(3.0), switch=(45.0, FORCED))
    after = slice(45_000, 90_000)
    rmse_dob = np.sqrt(np.mean((3.0 - y_dob[after]) ** 2))
    rmse_pi = np.sqrt(np.mean((3.0 - y_pi[after]) ** 2))
    assert rmse_dob < rmse_pi / 10


def test_saturation_is_not_mistaken_for_a_disturbance():
    # A 20 % step drives u_c far above u_max = 100 V^2 (Kp e = 500 V^2).  The observer
    # sees the applied u, so d_hat stays near 0; fed with u_c it would be ~ -400 V^2.
    _, d_hat, u = closed_loop("dob", 20_000, lambda t: 20.0)
    assert u.max() == 100.0
    assert np.max(np.abs(d_hat)) < 1.0


def test_anti_windup_limits_the_overshoot_after_saturation():
    plain, _, _ = closed_loop("dob", 60_000, step(8.0))
    aw, _, _ = closed_loop("dob", 60_000, step(8.0), params=dob.DobParams(anti_windup=True))
    assert aw.max() < plain.max()


def test_d_hat_has_feedthrough_from_y():
    params = dob.DobParams()
    filters = dob.discretize(params, DT)
    state = dob.initial_state(filters)
    base = dob.dob_output(params, filters, state, 1.0, 0.0)
    moved = dob.dob_output(params, filters, state, 1.0, 0.01)
    assert (moved.d_hat - base.d_hat) / 0.01 == pytest.approx(1.0 / (params.b * params.Tc), rel=1e-9)
    assert moved.u_c == pytest.approx(moved.u_fb - moved.d_hat, abs=1e-12)
    assert moved.v == pytest.approx(np.sqrt(moved.u), abs=1e-12)


@pytest.mark.parametrize("name, value, needle", [
    ("b", 0.0, "b = 0"),
    ("b", -0.1, "b = -0.1"),
    ("Tc", 0.0, "Tc = 0"),
    ("Tc", -0.1, "Tc = -0.1"),
    ("a", float("inf"), "a = inf"),
    ("Kp", -1.0, "Kp = -1"),
    ("u_max", -5.0, "u_max = -5"),
], ids=["b-zero", "b-negative", "Tc-zero", "Tc-negative", "a-inf", "Kp-negative", "u_max-below-u_min"])
def test_invalid_parameters_are_rejected(name, value, needle):
    params = dataclasses.replace(dob.DobParams(), **{name: value})
    assert any(needle in p for p in params.problems()), params.problems()
    with pytest.raises(ParameterError, match=name):
        params.validated()


def test_anti_windup_loop_is_checked_with_the_pi_bound():
    # with the observer, I <- I + Ts (u + d_hat - Ki I)/Kp while u saturates: d_hat does not depend on I
    Ts = 0.001
    at = dataclasses.replace(dob.DobParams(), anti_windup=True, Ki=2.0 * 25.0 / Ts)
    below = dataclasses.replace(at, Ki=1.99 * 25.0 / Ts)
    assert below.problems(Ts) == []
    assert [p for p in at.problems(Ts) if all(f"{n} = " in p for n in ("Ki", "Kp", "Ts"))]
    assert dataclasses.replace(at, anti_windup=False).problems(Ts) == []
