"""`tcpa-fmi validate`: FMUs against their committed Cross-Check reference cases, scenarios against theirs."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.validation import REFERENCE_RESULTS, check_fmu, check_scenario, compare, read_opt
from tcpa_fmi.fmu.build import build_fmu, fmu_sources
from tests.conftest import REPO

FMUS = [s.name for s in fmu_sources(REPO / "fmus")]


@pytest.mark.parametrize("name", FMUS, ids=FMUS)
def test_each_fmu_has_a_cross_check_reference_case(name):
    folder = REPO / "fmus" / name
    assert (folder / f"{name}_ref.csv").is_file()
    opt = read_opt(folder / f"{name}_ref.opt")
    assert opt["StepSize"] == 0.001 and opt["StopTime"] > opt["StartTime"] == 0.0


def test_validate_passes_on_both_flavors_and_says_what_it_did_not_replay(fmu_build, capsys):
    assert main(["validate", "--fmu-dir", str(fmu_build), "--no-scenarios"]) == 0
    out = capsys.readouterr().out
    assert f"checked {len(FMUS)} FMUs" in out and "native and python flavor" in out and "0 problem(s)" in out
    assert "not replayed: every scenario" in out


def test_a_changed_fmu_fails_validation_naming_variable_time_deviation_tolerance(tmp_path):
    fmu = build_fmu(REPO / "fmus" / "TcpaPlant", tmp_path, preset="ch3_4")
    problems = check_fmu("TcpaPlant", fmu, REPO / "fmus" / "TcpaPlant")
    by_variable = {p.variable: p for p in problems}
    assert "y" in by_variable, problems
    p = by_variable["y"]
    assert p.time is not None and p.deviation > p.tolerance > 0
    assert "deviation" in str(p) and "tolerance" in str(p)


@pytest.mark.parametrize("damage", ["missing", "truncated", "time-not-increasing"])
def test_a_bad_reference_file_is_a_problem_not_a_success(damage, fmu_dir, tmp_path):
    folder = tmp_path / "TcpaPlant"
    shutil.copytree(REPO / "fmus" / "TcpaPlant", folder)
    ref = folder / "TcpaPlant_ref.csv"
    lines = ref.read_text().splitlines()
    if damage == "missing":
        ref.unlink()
    elif damage == "truncated":
        ref.write_text(lines[0] + "\n")
    else:
        ref.write_text("\n".join([lines[0], lines[3], lines[2], lines[1]] + lines[4:]) + "\n")
    problems = check_fmu("TcpaPlant", fmu_dir / "TcpaPlant.fmu", folder)
    assert problems, damage
    assert any("reference" in p.message for p in problems), problems


def test_an_fmu_that_is_not_built_is_a_problem(tmp_path):
    problems = check_fmu("TcpaPlant", tmp_path / "TcpaPlant.fmu", REPO / "fmus" / "TcpaPlant")
    assert len(problems) == 1 and "not built" in problems[0].message


def test_a_scenario_replays_onto_its_committed_reference(fmu_dir):
    assert (REFERENCE_RESULTS / "ch4_3_arm").is_dir()
    assert check_scenario(load_scenario("ch4_3_arm"), fmu_dir) == []


def test_a_scenario_with_a_changed_parameter_fails_replay(fmu_dir, tmp_path):
    text = (REPO / "orchestration" / "scenarios" / "ch4_3_arm.toml").read_text()
    path = tmp_path / "ch4_3_arm.toml"
    path.write_text(text.replace('preset = "ch4_3_arm"\n\n[components.actuator1]',
                                 'preset = "ch4_3_arm"\nparameters = { Kp = 300.0 }\n\n[components.actuator1]'))
    problems = check_scenario(load_scenario(path), fmu_dir)
    assert any(p.variable == "arm.theta" for p in problems), problems


def test_a_scenario_whose_fmu_is_missing_is_reported_and_the_rest_goes_on(tmp_path):
    problems = check_scenario(load_scenario("ch4_3_arm"), tmp_path)
    assert len(problems) == 1 and "cannot run" in problems[0].message


def test_a_numerically_zero_signal_is_compared_absolutely():
    t = np.linspace(0.0, 1.0, 11)
    reference = np.rec.fromarrays([t, np.full(11, 1e-17)], names=["time", "e"])
    assert compare("S", np.rec.fromarrays([t, np.full(11, -2e-17)], names=["time", "e"]), reference) == []
    problems = compare("S", np.rec.fromarrays([t, np.full(11, 1e-9)], names=["time", "e"]), reference)
    assert len(problems) == 1 and problems[0].variable == "e"
