"""2-DOF PID design (SPEC 2.6): gains, characteristic polynomial, feedforward, pole validation."""

import math

import control
import numpy as np
import pytest

from tcpa_fmi.synthesis import pole_placement as pp

MODEL = pp.OpenLoopModel()


def sig4(x: float) -> float:
    return float(f"{x:.4g}")


@pytest.mark.parametrize("name, want", [("Kp", 81.01), ("Ki", 362.8), ("Kd", 4.031)], ids=["Kp", "Ki", "Kd"])
def test_thesis_gains_to_four_significant_digits(name, want):
    gains = pp.pid_gains(MODEL, pp.THESIS_POLES)
    assert sig4(getattr(gains, name)) == want


def test_thesis_kp_is_not_the_printed_digit_slip():
    assert abs(pp.pid_gains(MODEL, pp.THESIS_POLES).Kp - 81.001) > 5e-3


POLE_SETS = {
    "thesis": pp.THESIS_POLES,
    "three_real": (-3.0, -5.0, -20.0),
    "fast_pair": (complex(-30, 40), complex(-30, -40), -50.0),
}


@pytest.mark.parametrize("poles", POLE_SETS.values(), ids=POLE_SETS.keys())
def test_closed_loop_has_the_requested_roots(poles):
    gains = pp.pid_gains(MODEL, poles)
    assert pp.closed_loop_problems(MODEL, gains, poles) == []
    roots = np.sort_complex(np.roots(pp.closed_loop_polynomial(MODEL, gains)))
    np.testing.assert_allclose(roots, np.sort_complex(np.array(poles, dtype=complex)), rtol=1e-9)
    # cross-check with python-control: poles of the unity-feedback loop
    pid = control.tf([gains.Kd, gains.Kp, gains.Ki], [1, 0])
    plant = control.tf([MODEL.b0], list(MODEL.denominator))
    cl = np.sort_complex(control.poles(control.feedback(pid * plant, 1)))
    np.testing.assert_allclose(cl, np.sort_complex(np.array(poles, dtype=complex)), rtol=1e-7)


def test_wrong_gains_are_reported():
    gains = pp.pid_gains(MODEL, pp.THESIS_POLES)
    wrong = pp.PidGains(Kp=81.001, Ki=gains.Ki, Kd=gains.Kd)
    problems = pp.closed_loop_problems(MODEL, wrong, pp.THESIS_POLES)
    assert problems and "s^1" in problems[0]


@pytest.mark.parametrize("poles, fragment", [
    ((complex(1.0, 2.0), complex(1.0, -2.0), -3.0), "1+2j"),
    ((-1.0, -2.0, 0.5), "0.5+0j"),
    ((-1.0, -2.0, 0.0), "0+0j"),
], ids=["rhp_pair", "rhp_real", "on_axis"])
def test_unstable_poles_are_rejected_by_name(poles, fragment):
    with pytest.raises(pp.PolePlacementError, match="left half plane") as info:
        pp.pid_gains(MODEL, poles)
    assert fragment in str(info.value)


def test_non_conjugate_poles_are_rejected():
    with pytest.raises(pp.PolePlacementError, match="conjugate"):
        pp.pid_gains(MODEL, (complex(-1, 1), complex(-1, 2), -3.0))


def test_wrong_number_of_poles_is_rejected():
    with pytest.raises(pp.PolePlacementError, match="exactly 3"):
        pp.pid_gains(MODEL, (-1.0, -2.0))


def test_feedforward_is_inverse_model_times_reference_model():
    num, den = pp.feedforward(MODEL, pp.THESIS_TS_R)
    gff = control.tf(list(num), list(den))
    gol = control.tf([MODEL.b0], list(MODEL.denominator))
    gr_num, gr_den = pp.reference_model(pp.THESIS_TS_R)
    gr = control.tf(list(gr_num), list(gr_den))
    for w in (0.0, 0.63, 10.0, 100.0, 1000.0):
        s = 1j * w
        assert abs(gff(s) * gol(s) - gr(s)) < 1e-12 * max(1.0, abs(gr(s)))
    # biproper: high-frequency gain 1/(b0 Ts_r^2)
    assert num[0] / den[0] == pytest.approx(1.0 / (MODEL.b0 * pp.THESIS_TS_R ** 2))


def test_derivative_filter_keeps_poles_near_the_design():
    gains = pp.pid_gains(MODEL, pp.THESIS_POLES)
    roots = np.roots(pp.closed_loop_polynomial(MODEL, gains, Tf=0.005))
    slow = sorted(roots, key=abs)[:3]
    for want in pp.THESIS_POLES:
        assert min(abs(r - want) for r in slow) / abs(want) < 0.16
    assert all(r.real < 0 for r in roots)


P = pp.THESIS_POLES[0]


@pytest.mark.parametrize("poles, want", [
    ((complex(math.nan, P.imag), P.conjugate(), -10.5), ["p1 = nan+7.42462j (p1_re, p1_im) must be finite"]),
    ((P, P.conjugate(), complex(-10.5, math.inf)), ["p3 = -10.5+infj (p3_re, p3_im) must be finite"]),
    ((P, P.conjugate(), 0.0), ["p3 = 0+0j (p3_re, p3_im) is not in the open left half plane (Re >= 0): "
                               "the closed loop would be unstable"]),
    ((complex(P.real, 0.0), P.conjugate(), -10.5),
     ["poles p1 = -7.42462+0j (p1_re, p1_im), p2 = -7.42462-7.42462j (p2_re, p2_im), p3 = -10.5+0j (p3_re, p3_im) "
      "are not closed under complex conjugation: p2 has no conjugate partner, the gains would not be real"]),
], ids=["p1_re-nan", "p3_im-inf", "p3-unstable", "p1_im-zero"])
def test_pole_messages_name_the_parameters_of_each_pole(poles, want):
    assert pp.pole_problems(poles) == want
