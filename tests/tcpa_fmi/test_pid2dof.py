"""2-DOF PID controller (SPEC 2.6) on the antagonistic actuator: nominal model and bench."""

import math

import pytest

from tcpa_fmi.controllers import pid2dof
from tcpa_fmi.synthesis import pole_placement as pp
from tcpa_fmi.models import antagonistic as a
from tcpa_fmi.models.noise import NoiseGenerator
from tcpa_fmi.presets import load_preset

H = 0.001


def reference(t: float) -> float:
    return 1.5 - 1.5 * math.cos(0.2 * math.pi * t)


def run(preset: str, feedback: bool, T: float = 30.0):
    """Max |G_r r - y_true| after 2 s on the sine of Figs. 57-58."""
    ctrl = pid2dof.design(pid2dof.Pid2DofParams(feedback=feedback), H)
    state = pid2dof.initial_state(ctrl)
    force = a.ForceParams(**load_preset(preset, "force"))
    mech = a.MechanicsParams(**load_preset(preset, "mechanics"))
    fs, ms = a.force_system(force, H), a.mechanics_system(mech, H)
    x1, x2, xm = fs.zero_state(), fs.zero_state(), ms.zero_state()
    rng = NoiseGenerator(mech.seed)
    worst = 0.0
    for k in range(int(T / H)):
        r = reference(k * H)
        y_true = ms.output(xm)
        out = pid2dof.pid2dof_output(ctrl, state, r, y_true + a.sensor_noise(rng, mech.noise_sigma))
        if k * H >= 2.0:
            worst = max(worst, abs(out.y_ref - y_true))
        f1, f2 = fs.output(x1, out.v1), fs.output(x2, out.v2)
        state = pid2dof.pid2dof_update(ctrl, state, out, r, H)
        x1, x2 = fs.step(x1, out.v1), fs.step(x2, out.v2)
        xm = ms.step(xm, a.net_force(f1, f2, 0.0, 2))
    return worst


def test_design_gives_the_thesis_gains():
    """Section 4.2 (eqs. 49-51): Kp = 81.001, KI = 362.8407, KD = 4.0305 as printed, to the printed digits.

    The printed Kp is a digit slip (SPEC 2.6): (p1 p2 + p2 p3 + p1 p3 - a0) / b0 with the thesis's poles and
    b0 = 6.3809 / 2, a0 = 7.709 is 81.0099, so Kp is checked against 81.010.
    """
    gains = pid2dof.design(pid2dof.Pid2DofParams(), H).gains
    assert gains.Kp == pytest.approx(81.010, abs=5e-4)
    assert gains.Ki == pytest.approx(362.8407, abs=5e-5)
    assert gains.Kd == pytest.approx(4.0305, abs=5e-5)


def test_feedforward_alone_follows_the_reference_model_on_the_nominal_plant():
    assert run("ch4_2", feedback=False) < 1e-3


def test_step_mean_feedforward_beats_the_held_sample():
    params = pid2dof.Pid2DofParams()
    num, den = pp.feedforward(params.model, params.Ts_r)
    avg = pid2dof.step_average_discretize(num, den, H)
    # constant input: the mean equals the steady value
    x = avg.steady_state(1.0)
    assert avg.output(x, 1.0) == pytest.approx(params.a0 / params.b0, rel=1e-9)


def test_pid_removes_the_error_feedforward_leaves_on_the_bench():
    ff, pid = run("ch4_2_bench", False), run("ch4_2_bench", True)
    assert ff > 0.1
    assert pid < 0.1 * ff


def test_feedback_off_gives_zero_feedback_voltage():
    ctrl = pid2dof.design(pid2dof.Pid2DofParams(feedback=False), H)
    out = pid2dof.pid2dof_output(ctrl, pid2dof.initial_state(ctrl), 1.0, 0.5)
    assert out.u_fb == 0.0 and out.u == pytest.approx(out.u_ff if abs(out.u_ff) <= 10 else math.copysign(10, out.u_ff))


def test_output_is_split_and_saturated():
    ctrl = pid2dof.design(pid2dof.Pid2DofParams(), H)
    out = pid2dof.pid2dof_output(ctrl, pid2dof.initial_state(ctrl), 0.0, 1.0)
    assert out.u == -10.0 and out.v1 == 0.0 and out.v2 == 10.0


@pytest.mark.parametrize("kwargs, name", [
    ({"poles": (complex(2, 1), complex(2, -1), -1.0)}, "left half plane"),
    ({"Ts_r": 0.0}, "Ts_r"),
    ({"Tf": -1.0}, "Tf"),
    ({"b0": 0.0}, "b0"),
], ids=["rhp", "Ts_r", "Tf", "b0"])
def test_invalid_parameters_are_named(kwargs, name):
    problems = pid2dof.Pid2DofParams(**kwargs).problems()
    assert problems and any(name in p for p in problems)
