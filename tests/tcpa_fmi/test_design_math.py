"""The design mathematics of tcpa_fmi.synthesis against the thesis's numbers and analytic results."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tcpa_fmi.synthesis import pole_placement
from tcpa_fmi.synthesis.observer import q_filter_time_constant
from tcpa_fmi.synthesis.pi_placement import (PiGains, gains_for_phase_margin, gains_from_poles,
                                          poles_for_settling_time, poles_from_gains)
from tcpa_fmi.synthesis.reduction import first_order
from tcpa_fmi.synthesis.reference_models import imc_lambda, pid_poles
from tcpa_fmi.errors import ParameterError

STANDING = (0.1399, 0.09062)  # ch3_3_standing: b/(s + a)


def test_thesis_dob_gains_place_poles_that_give_them_back():
    """3.3: Kp = 25, Ki = 2 (T_I = 12.5 s) place s^2 + 2.4054 s + 0.18124; --poles with them returns 25, 2."""
    a, b = STANDING
    poles = poles_from_gains(a, b, PiGains(25.0, 2.0))
    assert [p.real for p in poles] == pytest.approx([-0.0778679, -2.3275321], abs=1e-6)
    assert all(p.imag == 0 for p in poles)
    back = gains_from_poles(a, b, poles)
    assert back.Kp == pytest.approx(25.0, rel=1e-12) and back.Ki == pytest.approx(2.0, rel=1e-12)
    # the PI zero -Ki/Kp = -0.08 nearly cancels the slow pole: hence no overshoot (SPEC 2.2)
    assert abs(-2.0 / 25.0 - poles[0].real) < 0.003


def test_pid2dof_thesis_poles_from_bandwidth_and_damping():
    poles = pid_poles(10.5, 1 / math.sqrt(2))
    assert np.allclose(sorted(poles, key=lambda p: (p.real, p.imag)),
                       sorted(pole_placement.THESIS_POLES, key=lambda p: (p.real, p.imag)), atol=1e-12)
    g = pole_placement.pid_gains(pole_placement.OpenLoopModel(), poles)
    assert (round(g.Kp, 3), round(g.Ki, 2), round(g.Kd, 4)) == (81.010, 362.84, 4.0305)


def test_imc_lambda_from_the_thesis_rise_time():
    """3.4: the 10-90 % rise time of F = 1/(lambda s + 1)^3 is 4.22 lambda; lambda = 0.5 s <-> 2.110 s."""
    assert imc_lambda(2.110, 3) == pytest.approx(0.5, abs=2e-4)
    assert imc_lambda(math.log(9.0), 1) == pytest.approx(1.0, rel=1e-12)


def test_settling_time_design_cancels_the_plant_pole():
    a, b = STANDING
    poles = poles_for_settling_time(a, 4.0)
    g = gains_from_poles(a, b, poles)
    assert g.Ki / g.Kp == pytest.approx(a, rel=1e-12)  # PI zero on the plant pole
    assert b * g.Kp == pytest.approx(math.log(50.0) / 4.0, rel=1e-12)  # T = bKp/(s + bKp): 2 % in 4 s


def test_phase_margin_design_meets_it_on_the_full_model():
    num, den = (94.44,), (1.0, 92.5, 2269.0, 836.9)
    g = gains_for_phase_margin(num, den, 2.0, 60.0)
    s = 2.0j
    loop = (g.Kp + g.Ki / s) * np.polyval(num, s) / np.polyval(den, s)
    assert abs(loop) == pytest.approx(1.0, rel=1e-12)
    assert 180.0 + math.degrees(np.angle(loop)) == pytest.approx(60.0, abs=1e-9)


def test_reduction_keeps_the_dominant_pole_and_the_static_gain():
    m = first_order((94.44,), (1.0, 92.5, 2269.0, 836.9))
    assert m.a == pytest.approx(0.3745, abs=1e-4)  # SPEC 1.1: thermal pole -0.3745
    assert m.dc_gain == pytest.approx(94.44 / 836.9, rel=1e-12)
    assert first_order((0.09062,), (1.0, 0.1399)) == type(m)(0.1399, 0.09062)


def test_q_filter_is_the_thesis_value_at_one_millisecond_and_grows_with_noise():
    tc, _ = q_filter_time_constant(0.09062, 0.001)
    assert tc == pytest.approx(0.1, rel=1e-12)
    noisy, reason = q_filter_time_constant(0.09062, 0.001, noise_sigma=0.05)
    assert noisy > 0.1 and "noise" in reason
    assert 0.05 / (0.09062 * noisy) == pytest.approx(1.0, rel=1e-9)  # noise in u = 1 % of u_max


@pytest.mark.parametrize("poles, text", [((1.0, -2.0), "open left half plane"), ((-1 + 1j, -2.0), "conjugation"),
                                         ((-1.0,), "exactly 2")], ids=["unstable", "not-conjugate", "count"])
def test_bad_poles_are_refused_with_a_reason(poles, text):
    with pytest.raises(ParameterError, match=text):
        gains_from_poles(*STANDING, poles)


def test_unstable_plant_has_no_first_order_design():
    with pytest.raises(ParameterError, match="unstable"):
        first_order((1.0,), (1.0, -0.5))
