"""The Python API (tcpa_fmi.run, sweep, fmu_path, build, identify): the CLI's numbers, files and errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fmpy.util import read_csv

import tcpa_fmi
from tcpa_fmi.orchestration import cli
from tcpa_fmi.orchestration.errors import MissingFmuError, OverrideError, ScenarioError
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.locations import FMU_DIR_VARIABLE

SCENARIO = "ch3_2_step"
CASES = ["controller-PI_amplitude-6", "controller-PI-AW_amplitude-6"]


@pytest.fixture(scope="module")
def cli_results(fmu_build, tmp_path_factory):
    """``tcpa-fmi run ch3_2_step`` on the suite's native FMUs: its results folder."""
    out = tmp_path_factory.mktemp("cli_run")
    assert cli.main(["run", SCENARIO, "--fmu-dir", str(fmu_build), "--out", str(out)]) == 0
    return out


def test_run_returns_the_arrays_and_metrics_the_cli_writes(fmu_build, cli_results, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = tcpa_fmi.run(SCENARIO, cases=CASES, fmu_dir=fmu_build)
    assert sorted(result.results) == sorted(CASES)
    written = {e["case"]: e["metrics"] for e in json.loads((cli_results / SCENARIO / "metrics.json").read_text())}
    for case in CASES:
        expected = read_csv(str(cli_results / SCENARIO / f"{case}.csv"))
        got = result.results[case]
        assert got.dtype.names == expected.dtype.names
        assert got.dtype.names[0] == "time" and "plant.y" in got.dtype.names
        for name in expected.dtype.names:
            np.testing.assert_array_equal(got[name], expected[name], err_msg=name)
        assert result.metrics[case] == pytest.approx(written[case], rel=0, abs=0, nan_ok=True)
    assert result.out_dir is None and result.files == []
    assert list(tmp_path.iterdir()) == []  # out=None writes nothing


def test_run_with_out_writes_the_files_the_cli_writes(fmu_build, cli_results, tmp_path):
    result = tcpa_fmi.run(SCENARIO, fmu_dir=fmu_build, out=tmp_path)
    assert result.out_dir == tmp_path / SCENARIO
    assert sorted(p.name for p in result.out_dir.iterdir()) == sorted(p.name for p in (cli_results / SCENARIO).iterdir())
    for case in load_scenario(SCENARIO).cases():
        name = f"{case.name}.csv"
        assert (result.out_dir / name).read_bytes() == (cli_results / SCENARIO / name).read_bytes(), name
    assert all(p.is_file() for p in result.files) and tmp_path / "report.md" in result.files
    assert result.claims and all(c.agrees for c in result.claims)


def test_run_set_changes_the_gain_as_the_cli_set_does(fmu_build, tmp_path):
    case = CASES[1]
    assert cli.main(["run", SCENARIO, "--fmu-dir", str(fmu_build), "--out", str(tmp_path),
                     "--set", "controller.Kp=30"]) == 0
    expected = read_csv(str(tmp_path / SCENARIO / f"{case}.csv"))
    changed = tcpa_fmi.run(SCENARIO, cases=[case], set={"controller.Kp": 30.0}, fmu_dir=fmu_build)
    nominal = tcpa_fmi.run(SCENARIO, cases=[case], fmu_dir=fmu_build)
    np.testing.assert_array_equal(changed.results[case]["plant.y"], expected["plant.y"])
    assert not np.array_equal(changed.results[case]["plant.y"], nominal.results[case]["plant.y"])


@pytest.mark.parametrize("kwargs, error, words", [
    ({"set": {"controller.Kp": "abc"}}, OverrideError, "--set controller.Kp=abc: 'abc' is not a Real (PiController.Kp)"),
    ({"set": {"nosuch.Kp": 1.0}}, OverrideError, "--set nosuch.Kp=1.0: unknown component 'nosuch'"),
    ({"cases": ["no-such-case"]}, ScenarioError, "cases = ['no-such-case']: no such case"),
    ({"flavor": "java"}, ValueError, "flavor = 'java': must be one of native, python"),
], ids=["text_for_a_real", "unknown_component", "unknown_case", "unknown_flavor"])
def test_run_raises_the_cli_errors(fmu_build, tmp_path, kwargs, error, words):
    with pytest.raises(error) as caught:
        tcpa_fmi.run(SCENARIO, fmu_dir=fmu_build, out=tmp_path, **kwargs)
    assert words in str(caught.value)
    assert list(tmp_path.iterdir()) == []


def test_run_names_the_missing_fmu_of_an_explicit_folder(tmp_path):
    with pytest.raises(MissingFmuError, match="no such FMU in"):
        tcpa_fmi.run(SCENARIO, fmu_dir=tmp_path)


def test_fmu_path_builds_into_the_default_folder_on_first_use_only(tmp_path, monkeypatch):
    monkeypatch.setenv(FMU_DIR_VARIABLE, str(tmp_path))
    path = tcpa_fmi.fmu_path("Reference")
    assert path == tmp_path / "Reference.fmu" and path.is_file()
    built = path.stat().st_mtime_ns
    assert tcpa_fmi.fmu_path("Reference") == path and path.stat().st_mtime_ns == built
    with pytest.raises(MissingFmuError, match="no FMU source named NoSuchFmu"):
        tcpa_fmi.fmu_path("NoSuchFmu")


def test_sweep_runs_serially_with_one_worker(fmu_build, tmp_path):
    result = tcpa_fmi.sweep(SCENARIO, ["controller.Kp=pct:10"], 4, cases=[CASES[1]], workers=1,
                                 out=tmp_path, fmu_dir=fmu_build)
    assert result.out_dir == tmp_path / f"{SCENARIO}-sweep"
    assert result.summary["samples"] == 4 and result.summary["failed_runs"] == 0
    assert len({row["values"]["controller.Kp"] for row in result.rows}) == 4


def test_api_functions_survive_the_import_of_the_packages_that_implement_them():
    import tcpa_fmi.orchestration.controller_design.api  # noqa: F401
    import tcpa_fmi.orchestration.sweeps.run  # noqa: F401

    assert callable(tcpa_fmi.sweep) and tcpa_fmi.sweep.__module__ == "tcpa_fmi.orchestration.api"
    assert callable(tcpa_fmi.design) and tcpa_fmi.design.__module__ == "tcpa_fmi.orchestration.api"
