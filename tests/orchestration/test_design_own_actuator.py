"""docs/design.md, "Your own actuator": from a pulse record of a non-thesis actuator to a designed controller,
and on to the servo FMU of README "Your own actuator" (issue 15, item 4)."""

from __future__ import annotations

import importlib.util
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.controller_design.mismatch import mismatch_warnings
from tcpa_fmi.orchestration.export_fmu.export import host_folder
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import find_case, load_scenario
from tcpa_fmi.orchestration.start_values import with_options
from tcpa_fmi.presets import load_preset
from tests.orchestration.test_export_fmu import _drive

REPO = Path(__file__).resolve().parents[2]


def _record_module():
    spec = importlib.util.spec_from_file_location("own_actuator_record", REPO / "docs" / "own_actuator_record.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_record_identify_design_and_the_warning_that_goes_away(design_fmus, tmp_path):
    record = tmp_path / "bench.csv"
    _record_module().record(str(record))
    plant = tmp_path / "plant.toml"
    assert main(["identify", str(record), "--order", "1", "--out", str(plant), "--plot", str(tmp_path / "fit.png"),
                 "--decimate", "20"]) == 0
    identified = load_preset(plant, "plant")
    assert identified["a0"] == pytest.approx(0.6, rel=0.01) and identified["b0"] == pytest.approx(0.35, rel=0.01)
    ctrl = tmp_path / "dob.toml"
    assert main(["design", str(plant), "--controller", "dob", "--overshoot", "0.5", "-o", str(ctrl),
                 "--fmu-dir", str(design_fmus)]) == 0
    designed = tomllib.loads(ctrl.read_text())
    assert designed["design"]["plant"]["a0"] == identified["a0"]
    assert designed["dob"]["a"]["value"] == pytest.approx(identified["a0"], rel=1e-12)
    scenario = load_scenario("ch3_3_dob")
    assert len(mismatch_warnings(scenario, {"plant": str(plant)})) == 1  # the thesis's DOB on the user's plant
    assert mismatch_warnings(scenario, {"plant": str(plant), "controller": str(ctrl)}) == []


def test_record_to_tuned_pi_aw_to_servo_fmu_that_fmpy_runs_as_the_run_does(design_fmus, tmp_path, capsys):
    """The whole path of item 4: identify bench.csv --order 1, design --controller pi-aw --tune (a short budget),
    export-fmu ch3_2_step's PI-AW case with both presets and --input controller.r for this machine only; FMPy
    driving the servo FMU's r with the run's reference gives the run of the same case bit for bit, and the servo
    tracks the 1 % step (2 % band by 20 s, overshoot within the design's 0.5 %)."""
    record = tmp_path / "bench.csv"
    _record_module().record(str(record))
    plant, ctrl, servo = tmp_path / "plant.toml", tmp_path / "ctrl.toml", tmp_path / "my_servo.fmu"
    assert main(["identify", str(record), "--order", "1", "--out", str(plant), "--decimate", "20"]) == 0
    assert main(["design", str(plant), "--controller", "pi-aw", "--overshoot", "0.5", "--tune",
                 "--max-evaluations", "8", "-o", str(ctrl), "--fmu-dir", str(design_fmus)]) == 0
    printed = capsys.readouterr().out
    before, after = (float(x) for x in re.search(r"ITAE sum before (\S+) % s\^2, after (\S+) % s\^2", printed).groups())
    assert after <= before
    designed = tomllib.loads(ctrl.read_text())["design"]
    assert designed["tuned"] is True and designed["plant"]["a0"] == load_preset(plant, "plant")["a0"]
    case = "controller-PI-AW_amplitude-1"
    presets = ["--preset", f"plant={plant}", "--preset", f"controller={ctrl}"]
    assert main(["export-fmu", "ch3_2_step", "--case", case, *presets, "--input", "controller.r", "-o", str(servo),
                 "--fmu-dir", str(design_fmus), "--platform", "host"]) == 0
    out, err = capsys.readouterr()
    assert "warning" not in err  # the controller runs on the plant it was designed for
    assert f"binaries for {host_folder(2)})" in out
    md = read_model_description(str(servo))
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["controller.r"]
    outputs = [u.variable.name for u in md.outputs]
    scenario = with_options(load_scenario("ch3_2_step"), {"plant": str(plant), "controller": str(ctrl)})
    with Master(scenario, design_fmus) as master:
        run = master.run_case(find_case(scenario, case))
    rows = _drive(servo, {"controller.r": run["reference.r"]}, outputs, 0.001, len(run) - 1, 2)
    for j, name in enumerate(outputs):
        np.testing.assert_array_equal(rows[:, j], run[name], err_msg=name)
    y, t = rows[:, outputs.index("plant.y")], run["time"]
    assert np.all(np.abs(y[t >= 15.0] - 1.0) <= 0.02) and y.max() <= 1.005
    tuned = load_preset(ctrl, "pi")
    assert tuned["anti_windup"] is True and (tuned["Kp"], tuned["Ki"]) != (80.0, 20.0)
