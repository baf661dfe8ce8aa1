"""Lab plant (SPEC 1.2): physics, integration accuracy, noise, linearisation against the thesis models."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models import lab_plant as lp
from tcpa_fmi.models.lti import zoh_discretize
from tcpa_fmi.presets import load_preset

DT = 0.001
PRESETS = ["lab_ch3_2", "lab_ch3_3", "lab_ch3_4"]


def run(params, v, n, state=None, load=0.0, wind=0.0, rng=None):
    """Step the lab plant n times with constant inputs; return the states (including the first)."""
    rng = rng or lp.make_rng(params)
    state = state or lp.initial_state(params, rng)
    states = [state]
    for _ in range(n):
        state = lp.lab_update(params, state, v, load, wind, DT, rng)
        states.append(state)
    return states


def at_equilibrium(params, v, wind=0.0):
    dT, y = lp.equilibrium(params, v, wind)
    return lp.LabState(dT, y, 0.0, 0.0)


def test_simulation_settles_at_the_equilibrium():
    params = lp.params_from_preset("lab_ch3_2")
    final = run(params, 4.0, 40_000)[-1]
    dT, y = lp.equilibrium(params, 4.0)
    assert final.dT == pytest.approx(dT, rel=1e-5)
    assert final.y == pytest.approx(y, rel=1e-5)


@pytest.mark.parametrize("preset", PRESETS, ids=PRESETS)
def test_steady_displacement_grows_with_v_squared(preset):
    params = lp.params_from_preset(preset)
    v = 0.5 * load_preset(preset, "lab_plant")["v_op"]
    _, y1 = lp.equilibrium(params, v)
    _, y2 = lp.equilibrium(params, 2 * v)
    # Joule heating: doubling v quadruples the power; the convection growing with dT
    # takes a little off.  A response linear in v would give 2.
    assert 3.3 < y2 / y1 < 4.0


def test_rk4_matches_a_tight_reference_solution():
    params = lp.params_from_preset("lab_ch3_4")  # fastest mechanics: two RK4 sub-steps per 1 ms
    states = run(params, 3.0, 2000)

    def rhs(_, x):
        dT, y, w = x
        R = lp.resistance(params, dT)
        dTdt = (9.0 / R - lp.heat_transfer(params, dT, 0.0) * params.Sc * dT) / params.Cv
        return [dTdt, w, (1000.0 * params.c * dT - params.d * w - params.k * y) / params.m]

    ref = solve_ivp(rhs, (0.0, 2.0), [0.0, 0.0, 0.0], method="Radau", rtol=1e-11, atol=1e-13,
                    t_eval=np.arange(2001) * DT)
    y = np.array([s.y for s in states])
    assert np.max(np.abs(y - ref.y[1])) < 1e-7
    assert states[-1].dT == pytest.approx(ref.y[0][-1], rel=1e-9)


def test_wind_raises_the_cooling_rate():
    params = lp.params_from_preset("lab_ch3_3")
    v = load_preset("lab_ch3_3", "lab_plant")["v_op"]
    start = at_equilibrium(params, v)
    calm = run(params, v, 3000, state=start)[-1]
    windy = run(params, v, 3000, state=start, wind=1.5)[-1]
    assert calm.dT == pytest.approx(start.dT, rel=1e-6)  # stays at rest without wind
    assert windy.dT < start.dT - 10.0  # the 1.5 m/s step cools the actuator
    assert windy.y < start.y - 1.0
    assert lp.thermal_rate(params, v, 1.5) > 2.0 * lp.thermal_rate(params, v, 0.0)
    still = dataclasses.replace(params, h_wind=0.0)
    assert run(still, v, 3000, state=start, wind=1.5)[-1].dT == pytest.approx(start.dT, rel=1e-6)


def test_natural_convection_grows_with_temperature():
    params = lp.params_from_preset("lab_ch3_2")
    assert lp.heat_transfer(params, 80.0, 0.0) > lp.heat_transfer(params, 20.0, 0.0) * 1.03
    # so the small-signal cooling rate rises with the operating point
    assert lp.thermal_rate(params, 7.0) > lp.thermal_rate(params, 3.0) * 1.03


def test_resistance_varies_a_few_percent():
    params = lp.params_from_preset("lab_ch3_2")
    change = lp.resistance(params, 100.0) / params.R0 - 1.0
    assert 0.01 < change < 0.1


def test_same_seed_same_noise_other_seed_other_noise():
    params = lp.params_from_preset("lab_ch3_2")
    a = [lp.lab_output(params, s).y for s in run(params, 4.0, 2000)]
    b = [lp.lab_output(params, s).y for s in run(params, 4.0, 2000)]
    other = dataclasses.replace(params, seed=params.seed + 1)
    c = [lp.lab_output(other, s).y for s in run(other, 4.0, 2000)]
    assert a == b
    assert max(abs(x - z) for x, z in zip(a, c)) > params.sigma


def test_noise_is_white_with_sigma():
    params = lp.params_from_preset("lab_ch3_2")
    states = run(params, 0.0, 20_000)
    noise = np.array([lp.lab_output(params, s).y - s.y for s in states])
    assert noise.std() == pytest.approx(params.sigma, rel=0.03)
    assert abs(noise.mean()) < 4 * params.sigma / math.sqrt(noise.size)
    assert abs(np.corrcoef(noise[:-1], noise[1:])[0, 1]) < 0.03
    assert all(s.y == 0.0 for s in states)  # no input: the true displacement stays at rest


def test_coil_contact_limits_the_contraction():
    params = lp.params_from_preset("lab_ch3_3")
    states = run(params, 10.0, 30_000)
    y = np.array([s.y for s in states])
    assert y.max() == params.y_max
    touching = [s for s in states if s.y == params.y_max]
    assert len(touching) > 1000 and all(s.y_dot <= 0.0 for s in touching)
    # it releases when the heating stops
    cooled = run(params, 0.0, 10_000, state=states[-1])[-1]
    assert cooled.y < params.y_max - 5.0


def test_load_stretches_the_actuator():
    params = lp.params_from_preset("lab_ch3_2")
    state = run(params, 0.0, 2000, load=0.01)[-1]
    assert state.y == pytest.approx(-1000.0 * 0.01 / params.k, rel=1e-4)  # 10 mN on 44.7 N/m: -0.22 mm


CASES = [
    ("lab_ch3_2", "ch3_2", "v_op", "wind_op"),
    ("lab_ch3_4", "ch3_4", "v_op", "wind_op"),
]


@pytest.mark.parametrize("lab, thesis, v_key, w_key", CASES, ids=["ch3_2", "ch3_4"])
def test_linearisation_is_close_to_the_thesis_model(lab, thesis, v_key, w_key):
    params = lp.params_from_preset(lab)
    op = load_preset(lab, "lab_plant")
    num, den = lp.linearize(params, op[v_key], op[w_key])
    plant = load_preset(thesis, "plant")
    assert num[0] == pytest.approx(plant["b0"], rel=1e-3)
    assert den[1:] == pytest.approx((plant["a2"], plant["a1"], plant["a0"]), rel=1e-3)


@pytest.mark.parametrize("v_key, w_key, thesis, b_tol", [
    ("v_op", "wind_op", "ch3_3_standing", 1e-3),
    ("v_op_forced", "wind_forced", "ch3_3_forced", 0.3),  # wind changes a, not b: see lab_ch3_3.toml
], ids=["standing", "forced"])
def test_linearisation_is_close_to_the_first_order_models(v_key, w_key, thesis, b_tol):
    params = lp.params_from_preset("lab_ch3_3")
    op = load_preset("lab_ch3_3", "lab_plant")
    num, den = lp.linearize(params, op[v_key], op[w_key])
    dominant = min(abs(p) for p in np.roots(den))
    mechanics = den[-1] / dominant  # k/m: the remaining quadratic at s = 0
    plant = load_preset(thesis, "plant")
    assert dominant == pytest.approx(plant["a0"], rel=1e-3)
    assert num[0] / mechanics == pytest.approx(plant["b0"], rel=b_tol)
    assert min(abs(p) for p in np.roots(den) if abs(p) > dominant * 1.01) > 100 * dominant


@pytest.mark.parametrize("preset", PRESETS, ids=PRESETS)
def test_linearisation_predicts_small_steps_of_the_nonlinear_model(preset):
    params = dataclasses.replace(lp.params_from_preset(preset), sigma=0.0)
    v_op = load_preset(preset, "lab_plant")["v_op"]
    start = at_equilibrium(params, v_op)
    du = 0.01 * v_op ** 2
    n = 5000
    y = np.array([s.y for s in run(params, math.sqrt(v_op ** 2 + du), n, state=start)]) - start.y
    system = zoh_discretize(*lp.linearize(params, v_op), DT)
    x, y_lin = system.zero_state(), []
    for _ in range(n + 1):
        y_lin.append(system.output(x))
        x = system.step(x, du)
    # a 1 % power step: the nonlinearity contributes a second-order (~1 %) deviation
    assert np.max(np.abs(y - np.array(y_lin))) < 0.02 * np.max(np.abs(y_lin))


@pytest.mark.parametrize("name, value, needle", [
    ("Cv", 0.0, "Cv"),
    ("R0", -1.0, "R0"),
    ("Sc", 0.0, "Sc"),
    ("m", 0.0, "m = 0"),
    ("k", -5.0, "k = -5"),
    ("c", 0.0, "c = 0"),
    ("y_max", 0.0, "y_max"),
    ("sigma", -0.001, "sigma"),
    ("alpha_R", 0.05, "alpha_R"),
    ("d", float("nan"), "d = nan"),
    ("seed", -1, "seed"),
], ids=lambda x: str(x))
def test_invalid_parameters_are_rejected(name, value, needle):
    params = dataclasses.replace(lp.LabPlantParams(), **{name: value})
    problems = params.problems()
    assert any(needle in p for p in problems), problems
    with pytest.raises(ParameterError, match=name):
        params.validated()


def test_no_cooling_is_rejected():
    problems = lp.LabPlantParams(h0=0.0, h_nat=0.0).problems()
    assert any("h0" in p and "h_nat" in p for p in problems)


def test_defaults_are_the_lab_ch3_2_preset():
    assert lp.LabPlantParams() == lp.params_from_preset("lab_ch3_2")


@pytest.mark.parametrize("preset, count", [("lab_ch3_2", 1), ("lab_ch3_3", 1), ("lab_ch3_4", 2)],
                         ids=["lab_ch3_2", "lab_ch3_3", "lab_ch3_4"])
def test_the_mechanics_set_the_substeps_of_the_presets(preset, count):
    params = lp.params_from_preset(preset)
    assert lp.thermal_rate_bound(params) < 0.1 * lp.mechanical_rate(params)
    assert lp.substeps(params, DT) == count


def test_thermal_rate_bound_covers_the_linearised_rate():
    params = lp.params_from_preset("lab_ch3_3")
    for v, wind in [(0.0, 0.0), (5.0, 1.5), (10.0, 20.0)]:
        assert lp.thermal_rate(params, v, wind) <= lp.thermal_rate_bound(params)


def test_fast_cooling_gets_thermal_substeps():
    # h0 = 1e7: lambda_th ~ 3e4 1/s, far faster than the mechanics (139 1/s): one sub-step per
    # 1 ms (the mechanical count) has h lambda = 31 and RK4 diverges; the thermal count is stable
    params = dataclasses.replace(lp.LabPlantParams(), h0=1e7)
    assert params.problems() == []
    assert lp.substeps(params, DT) > 100
    dT = run(params, 4.0, 100)[-1].dT
    assert dT == pytest.approx(lp.equilibrium(params, 4.0)[0], rel=1e-6)
    rng = lp.make_rng(params)
    state = lp.initial_state(params, rng)
    for _ in range(5):
        state = lp.lab_update(params, state, 4.0, 0.0, 0.0, DT, rng, n_sub=1)
    assert not abs(state.dT) < 1e6


@pytest.mark.parametrize("changes, names", [
    ({"d": 1e12}, ("d", "k", "m")),
    ({"k": 1e12}, ("d", "k", "m")),
    ({"m": 1e-9}, ("d", "k", "m")),
    ({"Sc": 1e12}, ("Sc", "h0", "h_nat", "h_wind", "alpha_R", "R0", "Cv")),
    ({"h0": 1e12}, ("h0",)),
    ({"h_nat": 1e12}, ("h_nat",)),
    ({"h_wind": 1e12}, ("h_wind",)),
    ({"Cv": 1e-12}, ("Cv",)),
], ids=["d", "k", "m", "Sc", "h0", "h_nat", "h_wind", "Cv"])
def test_rates_beyond_the_substep_cap_are_refused_naming_the_parameters(changes, names):
    params = dataclasses.replace(lp.LabPlantParams(), **changes)
    problems = params.problems()
    assert len(problems) == 1 and f"more than {lp.MAX_SUBSTEPS} RK4 sub-steps" in problems[0], problems
    assert all(f"{name} = " in problems[0] for name in names), problems


def test_rates_just_below_the_substep_cap_are_accepted():
    # d/m + sqrt(k/m) = 2.5e6 1/s: 10000 sub-steps per 1 ms
    params = dataclasses.replace(lp.LabPlantParams(), d=0.02 * (2.5e6 - 1e3) - 0.02 * math.sqrt(44.69 / 0.02))
    assert params.problems() == []
    assert lp.substeps(params, DT) <= lp.MAX_SUBSTEPS
