"""Internal model control and feedforward (SPEC 2.3, 2.4): design, nominal tracking, y_desired, rise time."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tcpa_fmi import metrics
from tcpa_fmi.controllers import imc
from tcpa_fmi.synthesis import imc as design
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models import hammerstein
from tcpa_fmi.models.lti import zoh_discretize
from tcpa_fmi.presets import load_preset

DT = 0.001
LAMBDAS = [0.25, 0.5, 0.75, 1.0]


def preset_params(**changes) -> imc.ImcParams:
    values = load_preset("ch3_4", "imc")
    values["lam"] = values.pop("lambda")
    return dataclasses.replace(imc.ImcParams(**values), **changes)


def nominal_plant(gain=1.0) -> hammerstein.HammersteinParams:
    p = preset_params()
    return hammerstein.HammersteinParams(order=3, a0=p.a0, a1=p.a1, a2=p.a2, b0=gain * p.b0)


def closed_loop(params, n, r, plant=None):
    """IMC against the Hammerstein plant; return t, r, y, outputs (arrays of ImcOutput fields)."""
    filters = imc.discretize(params, DT)
    state = imc.initial_state(filters)
    system = hammerstein.discretize(plant or nominal_plant(), DT)
    x = system.zero_state()
    t = np.arange(n) * DT
    rs, ys, outs = [], [], []
    for tk in t:
        rk = r(tk)
        y = system.output(x)
        out = imc.imc_output(params, filters, state, rk, y)
        state = imc.imc_update(params, filters, state, out, rk)
        x = system.step(x, hammerstein.joule_input(out.v))
        rs.append(rk)
        ys.append(y)
        outs.append(out)
    return t, np.array(rs), np.array(ys), imc.ImcOutput(*map(np.array, zip(*outs)))


def step(height, at=1.0):
    return lambda t: height if t >= at else 0.0


def test_preset_is_the_thesis_design():
    assert preset_params() == imc.ImcParams()
    assert preset_params().lam == 0.5


def test_controller_is_the_reference_model_over_the_plant():
    d = design.design_imc((42.09,), (1.0, 371.1, 1003.0, 44.09), 0.5)
    assert d.n == 3
    s = 1j * np.logspace(-2, 3, 30)
    g_c = np.polyval(d.controller_num, s) / np.polyval(d.controller_den, s)
    g_d = np.polyval(d.plant_num, s) / np.polyval(d.plant_den, s)
    f = 1.0 / (0.5 * s + 1.0) ** 3
    assert np.max(np.abs(g_c * g_d / f - 1.0)) < 1e-12
    assert len(d.controller_num) == len(d.controller_den)  # biproper


@pytest.mark.parametrize("lam", LAMBDAS, ids=[f"lambda={x}" for x in LAMBDAS])
def test_nominal_output_equals_y_desired(lam):
    # 2 %: the largest step that keeps u_c inside [0, 100] V^2 down to lambda = 0.25 s (peak 88 V^2)
    _, _, y, out = closed_loop(preset_params(lam=lam), 8000, step(2.0))
    assert out.u_c.max() < 100.0 and out.u_c.min() >= 0.0  # no saturation
    assert np.max(np.abs(out.e_M)) < 1e-9
    assert np.max(np.abs(y - out.y_desired)) < 1e-9


@pytest.mark.parametrize("lam", LAMBDAS, ids=[f"lambda={x}" for x in LAMBDAS])
def test_y_desired_is_the_sampled_reference_model(lam):
    _, r, _, out = closed_loop(preset_params(lam=lam), 8000, step(1.0))
    f_num, f_den = design.reference_model(lam, 3)
    f_d = zoh_discretize(f_num, f_den, DT)
    x, exact = f_d.zero_state(), []
    for rk in r:
        exact.append(f_d.output(x))
        x = f_d.step(x, rk)
    error = np.max(np.abs(out.y_desired - np.array(exact)))
    # the cascade of two ZOH discretisations is not the ZOH of the product:
    # measured 2.7e-4 of the step at lambda = 0.5 s, shrinking as 1/lambda.
    assert error < 1.5e-4 / lam
    assert error > 1e-7  # genuinely the cascade, not F_d itself


@pytest.mark.parametrize("lam", LAMBDAS, ids=[f"lambda={x}" for x in LAMBDAS])
def test_rise_time_is_4_22_lambda(lam):
    t, r, y, out = closed_loop(preset_params(lam=lam), int((2.0 + 12 * lam) / DT), step(2.0))
    assert out.u_c.max() < 100.0
    assert metrics.rise_time_s(t, y, r) == pytest.approx(4.22 * lam, rel=0.02)


def test_rise_time_factor_of_third_order_filter():
    assert design.rise_time_factor(3) == pytest.approx(4.22, abs=0.005)
    assert design.rise_time_factor(1) == pytest.approx(np.log(9.0), rel=1e-9)


def test_feedback_removes_the_model_error_feedforward_does_not():
    plant = nominal_plant(gain=0.8)  # the actual actuator is 20 % weaker than the model
    _, _, y_imc, out_imc = closed_loop(preset_params(), 15_000, step(3.0), plant)
    _, _, y_ff, out_ff = closed_loop(preset_params(feedforward=True), 15_000, step(3.0), plant)
    assert y_imc[-1] == pytest.approx(3.0, abs=1e-3)
    assert y_ff[-1] == pytest.approx(0.8 * 3.0, abs=1e-3)
    assert np.all(out_ff.e_M == 0.0)
    assert np.max(np.abs(out_ff.y_desired - out_imc.y_desired)) == 0.0


def test_feedforward_equals_imc_on_the_nominal_plant():
    _, _, y_imc, _ = closed_loop(preset_params(), 5000, step(3.0))
    _, _, y_ff, _ = closed_loop(preset_params(feedforward=True), 5000, step(3.0))
    assert np.max(np.abs(y_imc - y_ff)) < 1e-9


def test_saturation_and_sqrt_compensator():
    _, _, _, out = closed_loop(preset_params(lam=0.05), 3000, step(6.0))
    assert out.u_c.max() > 100.0
    assert out.u.max() == 100.0 and out.u.min() >= 0.0
    assert np.allclose(out.v, np.sqrt(out.u), atol=0, rtol=1e-15)


@pytest.mark.parametrize("changes, needle", [
    ({"lam": 0.0}, "lambda = 0"),
    ({"lam": -0.5}, "lambda = -0.5"),
    ({"a0": -44.09}, "a0 = -44.09: the model is unstable (Routh-Hurwitz: a0 > 0)"),
    ({"a1": -1003.0}, "<= a0 = 44.09: the model is unstable (Routh-Hurwitz: a2 a1 > a0)"),
    ({"a0": 0.0}, "a0 = 0.0: the model is unstable (Routh-Hurwitz: a0 > 0)"),
    ({"b0": 0.0}, "b0 = 0"),
    ({"u_max": -1.0}, "u_max"),
    ({"lam": float("nan")}, "lambda = nan"),
], ids=["lambda-zero", "lambda-negative", "unstable-a0", "unstable-a1", "integrator", "b0-zero",
        "u_max", "lambda-nan"])
def test_invalid_parameters_are_rejected(changes, needle):
    params = preset_params(**changes)
    assert any(needle in p for p in params.problems()), params.problems()
    with pytest.raises(ParameterError):
        params.validated()


def test_design_rejects_right_half_plane_zeros_and_poles():
    with pytest.raises(ParameterError, match="zero at s = 2"):
        design.design_imc((-1.0, 2.0), (1.0, 3.0, 2.0), 0.5)  # (2 - s)/((s+1)(s+2))
    with pytest.raises(ParameterError, match="pole at s = 1"):
        design.design_imc((1.0,), (1.0, -1.0), 0.5)
    with pytest.raises(ParameterError, match="lambda"):
        design.design_imc((1.0,), (1.0, 1.0), 0.0)
    assert design.design_imc((1.0, 2.0), (1.0, 3.0, 2.0), 0.5).n == 1


def _roots_stable(a0, a1, a2):
    return bool(np.all(np.roots([1.0, a2, a1, a0]).real < 0))


def test_routh_hurwitz_agrees_with_the_roots_away_from_the_boundary():
    """The controller's check (inequalities, no roots) against the roots of s^3 + a2 s^2 + a1 s + a0."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(2000):
        a0, a1, a2 = rng.choice([-1.0, 1.0], 3) * 10 ** rng.uniform(-2, 3, 3)
        margin = min(abs(a0), abs(a2), abs(a2 * a1 - a0) / max(abs(a2 * a1), abs(a0)))
        if margin < 1e-6:
            continue
        checked += 1
        problems = imc.ImcParams(a0=a0, a1=a1, a2=a2).problems()
        assert (not problems) == _roots_stable(a0, a1, a2), (a0, a1, a2, problems)
    assert checked > 1500


@pytest.mark.parametrize("a, expected", [
    ((1.0, 2.0, 3.0), []),
    ((-2.0, 1.0, 1.0), ["a0 = -2.0: the model is unstable (Routh-Hurwitz: a0 > 0)"]),
    ((1.0, 1.0, -3.0), ["a2 = -3.0: the model is unstable (Routh-Hurwitz: a2 > 0)",
                        "a2 a1 = -3.0 <= a0 = 1.0: the model is unstable (Routh-Hurwitz: a2 a1 > a0)"]),
    ((6.0, 2.0, 3.0), ["a2 a1 = 6.0 <= a0 = 6.0: the model is unstable (Routh-Hurwitz: a2 a1 > a0)"]),
], ids=["stable", "a0", "a2-and-product", "marginal"])
def test_imc_stability_problems_are_one_per_violated_inequality(a, expected):
    a0, a1, a2 = a
    params = imc.ImcParams(a0=a0, a1=a1, a2=a2)
    assert [p for p in params.problems() if "Routh" in p] == expected
