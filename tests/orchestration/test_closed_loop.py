"""The co-simulated PI loop against python-control's discrete closed loop (Gauss-Seidel semantics of master.py)."""

from __future__ import annotations

import textwrap

import control
import numpy as np
import pytest

from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.presets import load_preset

H = 0.001
STOP = 4.0
STEP_TIME = 1.0

SCENARIO = textwrap.dedent("""
    id = "closed_loop"
    stop_time = {stop}
    step_size = {h}
    connections = [["reference.r", "controller.r"], ["plant.y", "controller.y"], ["controller.v", "plant.v"]]
    record = ["controller.u", "controller.u_c", "plant.u"]

    [components.reference]
    fmu = "Reference"
    preset = "ch3_2"
    parameters = {{ kind = "step", start_time = {t0}, offset = 0.0, amplitude = {amplitude} }}

    [components.controller]
    fmu = "PiController"
    preset = "ch3_2"

    [components.plant]
    fmu = "TcpaPlant"
    preset = "{plant}"
""")


def run(fmu_dir, tmp_path, plant="ch3_2", amplitude=0.01, stop=STOP, h=H, overrides=None):
    path = tmp_path / f"closed_loop_{plant}.toml"
    path.write_text(SCENARIO.format(stop=stop, h=h, t0=STEP_TIME, amplitude=amplitude, plant=plant),
                    encoding="utf-8")
    scenario = load_scenario(path)
    with Master(scenario, fmu_dir, overrides=overrides) as master:
        return master.run_case(scenario.cases()[0])


def python_control_loop(plant: str, amplitude: float, t: np.ndarray) -> np.ndarray:
    p = load_preset(plant, "plant")
    n = p["order"]
    num = [p["b2"], p["b1"], p["b0"]][3 - n:]
    den = [1.0] + [p["a2"], p["a1"], p["a0"]][3 - n:]
    g = control.ss(control.tf(np.trim_zeros(num, "f"), den))
    gd = control.sample_system(g, H, "zoh")
    gains = load_preset("ch3_2", "pi")
    kp, ki = gains["Kp"], gains["Ki"]
    c = control.ss(control.tf([kp, ki * H - kp], [1.0, -1.0], H))  # Kp + Ki h/(z - 1): forward Euler
    loop = control.feedback(c * gd, 1)
    r = np.where(t >= STEP_TIME - H / 2, amplitude, 0.0)
    return control.forced_response(loop, T=t, U=r).outputs


@pytest.mark.parametrize("plant, amplitude", [("ch3_2", 0.01), ("ch3_3_standing", 0.01), ("ch3_2", 0.5)],
                         ids=["ch3_2-1pct", "ch3_3_standing-1pct", "ch3_2-0.5pct"])
def test_unsaturated_loop_equals_python_control(fmu_dir, tmp_path, plant, amplitude):
    result = run(fmu_dir, tmp_path, plant=plant, amplitude=amplitude, overrides={"controller.u_max": 1e9})
    t = result["time"]
    after = t >= STEP_TIME
    # never saturated and u > 0 after the step, so v = sqrt(u) and the plant's v^2 cancel
    np.testing.assert_array_equal(result["controller.u"], result["controller.u_c"])
    assert np.all(result["controller.u"][after] > 0)
    np.testing.assert_allclose(result["plant.u"], result["controller.u"], rtol=1e-12, atol=1e-15)
    expected = python_control_loop(plant, amplitude, t)
    assert np.abs(expected).max() > 0.5 * amplitude
    np.testing.assert_allclose(result["plant.y"], expected, rtol=0, atol=1e-6)


def test_default_limits_saturate_so_the_override_matters(fmu_dir, tmp_path):
    # with u_max = 100 a 1 % step saturates at the step (Kp e = 80 * 0.01 is small, so use 2 %)
    result = run(fmu_dir, tmp_path, amplitude=2.0, stop=2.0)
    assert (result["controller.u_c"] > result["controller.u"]).any()


@pytest.mark.parametrize("h, stop", [(0.001, 2.0), (0.003, 1.5)], ids=["1ms", "3ms"])
def test_time_column_is_k_times_h_exactly(fmu_dir, tmp_path, h, stop):
    result = run(fmu_dir, tmp_path, stop=stop, h=h)
    n = int(round(stop / h))
    assert len(result) == n + 1
    np.testing.assert_array_equal(result["time"], np.arange(n + 1) * h)
    assert result.dtype.names[0] == "time"
