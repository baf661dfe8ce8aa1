"""Antagonistic actuator models (SPEC 1.3) and the antagonistic P controller (SPEC 2.5)."""

import math
from tcpa_fmi.models.noise import NoiseGenerator

import control
import numpy as np
import pytest

from tcpa_fmi.controllers import antagonistic_p as ap
from tcpa_fmi.models import antagonistic as a

H = 0.001


def test_gvf_is_the_quotient_of_eqs_41_42():
    params = a.ForceParams()
    gvf = control.tf(list(params.numerator), list(params.denominator))
    gvy = control.tf([a.B_VY], [1, a.A1_VY, a.A0_VY])
    gfy = control.tf([a.B_FY], [1, a.A1_FY, a.A0_FY])
    for w in (0.0, 1.0, 46.0, 300.0):
        assert abs(gfy(1j * w) * gvf(1j * w) - gvy(1j * w)) < 1e-12 * abs(gvy(1j * w))


def test_eq43_as_printed_is_1e4_times_the_quotient():
    num, _ = a.g_vf_printed()
    ours = a.ForceParams().numerator
    np.testing.assert_allclose(np.array(num) / np.array(ours), a.EQ43_FACTOR, rtol=2e-3)


def test_force_has_direct_feedthrough():
    system = a.force_system(a.ForceParams(), H)
    assert system.d == pytest.approx(a.B_VY / a.B_FY)
    assert system.output(system.zero_state(), 10.0) > 0


@pytest.mark.parametrize("elements, v2, scale", [(2, 3.0, 0.5), (1, 0.0, 1.0)], ids=["pair", "single"])
def test_force_mechanics_chain_matches_gvy(elements, v2, scale):
    fs = a.force_system(a.ForceParams(), H)
    ms = a.mechanics_system(a.MechanicsParams(elements=elements), H)
    exact = a.pair_voltage_system(dt=H, elements=elements)
    x1, x2, xm, xe = fs.zero_state(), fs.zero_state(), ms.zero_state(), exact.zero_state()
    v1 = 8.0
    worst = 0.0
    for _ in range(15000):
        f1, f2 = fs.output(x1, v1), fs.output(x2, v2)
        xm = ms.step(xm, a.net_force(f1, f2, 0.0, elements))
        x1, x2 = fs.step(x1, v1), fs.step(x2, v2)
        xe = exact.step(xe, v1 - v2 if elements == 2 else v1)
        worst = max(worst, abs(ms.output(xm) - exact.output(xe)))
    final = scale * a.B_VY / a.A0_VY * (v1 - v2)
    assert exact.output(xe) == pytest.approx(final, rel=1e-3)
    assert worst < 1e-3 * abs(final)


def test_pair_is_half_as_compliant_as_one_element():
    one = a.mechanics_system(a.MechanicsParams(elements=1), H)
    two = a.mechanics_system(a.MechanicsParams(elements=2), H)
    assert two.output(two.steady_state(1.0)) == pytest.approx(one.output(one.steady_state(1.0)) / 2)


def test_bench_perturbation_moves_gain_and_slow_pole():
    b0, a1, a0 = a.perturbed_vy(1.08, 0.85)
    assert b0 / a0 == pytest.approx(1.08 * a.B_VY / a.A0_VY)
    nominal = sorted(np.roots([1, a.A1_VY, a.A0_VY]).real, key=abs)
    bench = sorted(np.roots([1, a1, a0]).real, key=abs)
    assert bench[0] == pytest.approx(0.85 * nominal[0])
    assert bench[1] == pytest.approx(nominal[1])


def test_sensor_noise_is_seeded_and_has_its_sigma():
    draw = lambda seed: [a.sensor_noise(NoiseGenerator(seed), 0.002) for _ in range(1)]
    assert draw(3) == draw(3) != draw(4)
    rng = NoiseGenerator(1)
    samples = [a.sensor_noise(rng, 0.002) for _ in range(20000)]
    assert np.std(samples) == pytest.approx(0.002, rel=0.03)
    assert a.sensor_noise(rng, 0.0) == 0.0


@pytest.mark.parametrize("params, name", [
    (a.ForceParams(b0_fy=0.0), "b0_fy"),
    (a.ForceParams(a0_vy=-1.0), "a0_vy"),
    (a.MechanicsParams(elements=3), "elements"),
    (a.MechanicsParams(noise_sigma=-0.1), "noise_sigma"),
    (a.MechanicsParams(a1_fy=float("nan")), "a1_fy"),
], ids=["b0_fy", "a0_vy", "elements", "noise_sigma", "nan"])
def test_invalid_parameters_are_named(params, name):
    problems = params.problems()
    assert problems and name in problems[0]


@pytest.mark.parametrize("u_c, antagonistic, want", [
    (4.0, True, (4.0, 4.0, 0.0)),
    (-4.0, True, (-4.0, 0.0, 4.0)),
    (25.0, True, (10.0, 10.0, 0.0)),
    (-25.0, True, (-10.0, 0.0, 10.0)),
    (-4.0, False, (0.0, 0.0, 0.0)),
    (25.0, False, (10.0, 10.0, 0.0)),
], ids=["pos", "neg", "sat_pos", "sat_neg", "single_neg", "single_sat"])
def test_split_of_eq40(u_c, antagonistic, want):
    assert tuple(ap.split(u_c, 10.0, antagonistic)) == want


def _p_loop(antagonistic: bool, T: float = 30.0):
    """P control of the pair (or one element) on the 0..3 % sine of Figs. 47-48."""
    params = ap.AntagonisticPParams(antagonistic=antagonistic)
    elements = 2 if antagonistic else 1
    fs = a.force_system(a.ForceParams(), H)
    ms = a.mechanics_system(a.MechanicsParams(elements=elements), H)
    x1, x2, xm = fs.zero_state(), fs.zero_state(), ms.zero_state()
    errors = []
    for k in range(int(T / H)):
        r = 1.5 - 1.5 * math.cos(0.2 * math.pi * k * H)
        y = ms.output(xm)
        out = ap.antagonistic_p_output(params, r, y)
        f1, f2 = fs.output(x1, out.v1), fs.output(x2, out.v2)
        xm = ms.step(xm, a.net_force(f1, f2, 0.0, elements))
        x1, x2 = fs.step(x1, out.v1), fs.step(x2, out.v2)
        errors.append(abs(r - y))
    return max(errors[10000:])


def test_antagonistic_pair_tracks_the_stretch_back_better_than_one_element():
    single, pair = _p_loop(False), _p_loop(True)
    assert pair < 0.7 * single
