"""docs/design.md, "Your own actuator": from a pulse record of a non-thesis actuator to a designed controller."""

from __future__ import annotations

import importlib.util
import tomllib
from pathlib import Path

import pytest

from orchestration.cli import main
from orchestration.design.mismatch import mismatch_warnings
from orchestration.scenario import load_scenario
from tcpa_fmi.presets import load_preset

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
