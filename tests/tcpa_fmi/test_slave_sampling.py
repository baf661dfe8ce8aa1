"""The pythonfmu slave base class: a discrete block samples at its own Ts whatever the communication step.

The slave classes are instantiated in process (as pythonfmu does inside an
FMU) and driven through their FMI methods: a communication step h = k Ts runs
k samples with the inputs held, any other h is refused with a logged error;
a continuous model still integrates exactly over h.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from tcpa_fmi.errors import ParameterError
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.build import load_slave_class
from tcpa_fmi.fmu.variables import samples_per_step

REPO = Path(__file__).resolve().parents[2]


def slave(name: str, **values):
    """A live slave of ``fmus/<name>`` with the given parameter values, after initialisation."""
    instance = load_slave_class(REPO / "fmus" / name)(instance_name="ctrl")
    instance.set_real([], [])
    for key, value in values.items():
        setattr(instance, key, value)
    instance.enter_initialization_mode()
    instance.exit_initialization_mode()
    return instance


def run_pi(step_size: float, stop_time: float = 1.0) -> tuple[float, float]:
    """u_c and the integral of a saturated PI-AW (r = 10, y = 0) at ``stop_time`` [s] stepping at ``step_size``."""
    ctrl = slave("PiController", anti_windup=True, Ts=0.001)
    vr = {v.name: i for i, v in enumerate(ctrl.variables)}
    ctrl.set_real([vr["r"], vr["y"]], [10.0, 0.0])
    steps = round(stop_time / step_size)
    for k in range(steps):
        ctrl.do_step(k * step_size, step_size)
    u_c, integral = ctrl.get_real([vr["u_c"], vr["integral"]])
    return u_c, integral


def test_pi_controller_gives_the_same_u_c_and_integral_at_1_ms_and_10_ms():
    fine, coarse = run_pi(0.001), run_pi(0.010)
    assert coarse[0] == pytest.approx(fine[0], rel=1e-12, abs=1e-12)
    assert coarse[1] == pytest.approx(fine[1], rel=1e-12, abs=1e-12)


def test_pi_controller_samples_at_ts_as_the_closed_form_says():
    """Saturated at u_max = 100 (Kp = 80, Ki = 20): I <- I + Ts (u_max - Ki I)/Kp, so after k samples
    I = (u_max/Ki) (1 - (1 - Ts Ki/Kp)^k), and u_c = Kp e + Ki I; 1000 samples of 1 ms by 100 steps of 10 ms."""
    expected_integral = 100.0 / 20.0 * (1.0 - (1.0 - 0.001 * 20.0 / 80.0) ** 1000)
    u_c, integral = run_pi(0.010)
    assert integral == pytest.approx(expected_integral, rel=1e-11)
    assert u_c == pytest.approx(80.0 * 10.0 + 20.0 * expected_integral, rel=1e-11)


def test_pi_controller_refuses_a_step_that_is_not_a_multiple_of_ts():
    ctrl = slave("PiController", anti_windup=True, Ts=0.001)
    with pytest.raises(ParameterError) as error:
        ctrl.do_step(0.0, 0.0015)
    assert error.value.problems == ["communication step h = 0.0015 is not a multiple of the sample period Ts = 0.001"]
    logged = [entry for entry in ctrl.log_queue if "communication step" in str(entry)]
    assert logged, "the refusal is logged"
    assert "ctrl: communication step h = 0.0015 is not a multiple of the sample period Ts = 0.001" in str(logged[0])


@pytest.mark.parametrize("step_size, Ts, expected", [
    (0.001, 0.001, 1), (0.01, 0.001, 10), (0.003, 0.001, 3), (0.1, 0.001, 100),
    (0.0015, 0.001, None), (0.0005, 0.001, None), (0.0, 0.001, None), (math.inf, 0.001, None),
], ids=lambda v: repr(v))
def test_samples_per_step_counts_whole_sample_periods_within_1e_9(step_size, Ts, expected):
    assert samples_per_step(step_size, Ts) == expected


DISCRETE = [i.name for i in interfaces.all_interfaces() if i.sampled]


def test_the_discrete_blocks_are_the_six_controllers():
    assert sorted(DISCRETE) == ["AntagonisticP", "ArmPiAw", "DobPiController", "ImcController", "PiController",
                                "Pid2Dof"]


@pytest.mark.parametrize("name", DISCRETE)
def test_every_controller_gives_the_same_outputs_at_1_ms_and_10_ms(name):
    def run(step_size):
        ctrl = slave(name)
        inputs = [i for i, v in enumerate(ctrl.variables) if v.causality == "input"]
        outputs = [i for i, v in enumerate(ctrl.variables) if v.causality == "output" and v.type == "Real"]
        ctrl.set_real(inputs, [0.5 + 0.1 * i for i in range(len(inputs))])
        for k in range(round(0.2 / step_size)):
            ctrl.do_step(k * step_size, step_size)
        return ctrl.get_real(outputs)

    fine, coarse = run(0.001), run(0.010)
    scale = max(1.0, *map(abs, fine))
    assert all(abs(a - b) <= 1e-12 * scale for a, b in zip(fine, coarse)), (fine, coarse)


def test_a_continuous_plant_still_integrates_over_any_step():
    plant = slave("TcpaPlant")
    vr = {v.name: i for i, v in enumerate(plant.variables)}
    plant.set_real([vr["v"]], [5.0])
    plant.do_step(0.0, 0.0015)
    assert plant.get_real([vr["y"]])[0] > 0.0


def test_the_slave_base_class_reads_the_interface():
    cls = load_slave_class(REPO / "fmus" / "PiController")
    assert cls.variables == interfaces.load("PiController").variables
    assert cls.preset == ("ch3_2", "pi")


def test_the_native_build_path_does_not_import_pythonfmu():
    code = ("import sys; from pathlib import Path; import tcpa_fmi.fmu.build as b;"
            "import tcpa_fmi.fmu.native_build as n;"
            "i = b.load_interface(Path('fmus/PiController')); n.interface_of(i, b.resolve_parameters(i));"
            "assert 'pythonfmu' not in sys.modules, 'pythonfmu imported'")
    import subprocess

    subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True)
