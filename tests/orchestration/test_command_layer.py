"""One command layer: each command run through its API function and through ``tcpa_fmi.orchestration.cli.main``
gives the same files, numbers, warnings and errors; nothing below the CLI imports from it."""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.orchestration import api, cli
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.sweeps import SweepOptionError
from tests.imports import imported_modules

REPO = Path(__file__).resolve().parents[2]
CLI_DIR = REPO / "orchestration" / "cli"
BELOW_THE_CLI = sorted(p for folder in (REPO / "tcpa_fmi", REPO / "orchestration") for p in folder.rglob("*.py")
                       if "__pycache__" not in p.parts and CLI_DIR not in p.parents
                       and p != REPO / "tcpa_fmi" / "__main__.py")  # ``python -m tcpa_fmi`` is the CLI
SCENARIO = "ch3_2_step"
CASE = "controller-PI-AW_amplitude-6"


@pytest.mark.parametrize("path", BELOW_THE_CLI, ids=[p.relative_to(REPO).as_posix() for p in BELOW_THE_CLI])
def test_no_module_below_the_cli_imports_from_it(path):
    assert sorted(m for m in imported_modules(path) if m.startswith("tcpa_fmi.orchestration.cli")) == []


def test_the_scan_sees_the_modules_it_guards():
    names = {p.relative_to(REPO).as_posix() for p in BELOW_THE_CLI}
    assert {"orchestration/api.py", "orchestration/builds.py", "orchestration/export_fmu/export.py",
            "tcpa_fmi/locations.py"} <= names
    assert not any(n.startswith("orchestration/cli/") for n in names)


def _both_raise(capsys, argv: list[str], call) -> tuple[str, str]:
    """The API's error message and the CLI's stderr for the same bad input; the CLI exits 2."""
    with pytest.raises(ScenarioError) as caught:
        call()
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return str(caught.value), err


def test_design_checks_robust_needs_tune_on_both_sides(capsys, tmp_path):
    message, err = _both_raise(capsys, ["design", "ch3_2", "--controller", "pi", "-o", str(tmp_path / "pi.toml"),
                                        "--robust", "plant.a0=pct:20"],
                               lambda: api.design("ch3_2", "pi", robust=("plant.a0=pct:20",)))
    assert "needs --tune" in message and f"tcpa-fmi: error: {message}" in err
    assert not (tmp_path / "pi.toml").exists()


def test_design_checks_samples_on_both_sides(capsys, tmp_path):
    message, err = _both_raise(capsys, ["design", "ch3_2", "--controller", "pi", "-o", str(tmp_path / "pi.toml"),
                                        "--tune", "--samples", "1"],
                               lambda: api.design("ch3_2", "pi", tune=True, samples=1))
    assert "--samples = 1: must be >= 2" in message and f"tcpa-fmi: error: {message}" in err


def test_sweep_checks_workers_on_both_sides(capsys, tmp_path):
    with pytest.raises(SweepOptionError) as caught:
        api.sweep(SCENARIO, ["controller.Kp=pct:10"], 2, workers=0, out=tmp_path)
    assert cli.main(["sweep", SCENARIO, "--vary", "controller.Kp=pct:10", "--samples", "2", "--workers", "0",
                     "--out", str(tmp_path)]) == 2
    assert f"tcpa-fmi: error: {caught.value}" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def _pair_controller(tmp_path: Path) -> dict[str, str]:
    """ch4_2_2dof's pair with its own voltage channel G_VY = 5/(s^2 + 10 s + 4): the thesis's Pid2Dof mismatches."""
    own = tmp_path / "own_pair.toml"
    own.write_text("[force]\nb0_vy = 5.0\na1_vy = 10.0\na0_vy = 4.0\nb0_fy = 2.58e4\na1_fy = 13.11\na0_fy = 2118.0\n\n"
                   "[mechanics]\nb0_fy = 2.58e4\na1_fy = 13.11\na0_fy = 2118.0\nelements = 2\nnoise_sigma = 0.0\n"
                   "seed = 1\n", encoding="utf-8")
    return {name: str(own) for name in ("force1", "force2", "mechanics")}


@pytest.mark.parametrize("command", ["run", "sweep", "export-fmu"])
def test_the_mismatch_warning_is_the_apis_and_the_cli_prints_it(tmp_path, capsys, caplog, command):
    """Both sides warn once, with the same text, before the work (stopped here by an empty FMU folder)."""
    presets = _pair_controller(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    calls = {"run": lambda: api.run("ch4_2_2dof", presets=presets, fmu_dir=empty, out=tmp_path / "out"),
             "sweep": lambda: api.sweep("ch4_2_2dof", ["mechanics.b0_fy=pct:10"], 2, presets=presets, fmu_dir=empty,
                                        out=tmp_path / "out", workers=1),
             "export-fmu": lambda: api.export_fmu("ch4_2_2dof", tmp_path / "out" / "x.fmu", case="no-such-case",
                                                  presets=presets, fmu_dir=empty)}
    extra = {"run": ["--out", str(tmp_path / "out")],
             "sweep": ["--vary", "mechanics.b0_fy=pct:10", "--samples", "2", "--workers", "1", "--out",
                       str(tmp_path / "out")],
             "export-fmu": ["--case", "no-such-case", "-o", str(tmp_path / "out" / "x.fmu")]}
    with caplog.at_level(logging.WARNING, logger=api.MISMATCH_LOGGER):
        with pytest.raises(Exception) as caught:
            calls[command]()
    warned = [r.getMessage() for r in caplog.records if r.name == api.MISMATCH_LOGGER]
    assert len(warned) == 1 and "keeps b0 = 3.19045" in warned[0]
    options = [x for name, path in presets.items() for x in ("--preset", f"{name}={path}")]
    code = cli.main([command, "ch4_2_2dof", *options, "--fmu-dir", str(empty), *extra[command]])
    assert code == caught.value.exit_code
    err = " ".join(capsys.readouterr().err.split())
    assert err.count(f"warning: {' '.join(warned[0].split())}") == 1
    assert f"tcpa-fmi: error: {' '.join(str(caught.value).split())}" in err
    assert not (tmp_path / "out").exists()


def test_run_writes_the_same_files_from_both_sides(fmu_build, tmp_path):
    assert cli.main(["run", SCENARIO, "--fmu-dir", str(fmu_build), "--out", str(tmp_path / "cli")]) == 0
    result = api.run(SCENARIO, fmu_dir=fmu_build, out=tmp_path / "api")
    cli_dir = tmp_path / "cli" / SCENARIO
    assert sorted(p.name for p in result.out_dir.iterdir()) == sorted(p.name for p in cli_dir.iterdir())
    for path in result.out_dir.glob("*.csv"):
        assert path.read_bytes() == (cli_dir / path.name).read_bytes(), path.name
    assert json.loads((result.out_dir / "metrics.json").read_text()) == json.loads((cli_dir / "metrics.json").read_text())


def test_sweep_gives_the_same_samples_from_both_sides(fmu_build, tmp_path):
    argv = ["sweep", SCENARIO, "--vary", "controller.Kp=pct:10", "--samples", "3", "--case", CASE, "--workers", "1",
            "--fmu-dir", str(fmu_build), "--out", str(tmp_path / "cli")]
    assert cli.main(argv) == 0
    result = api.sweep(SCENARIO, ["controller.Kp=pct:10"], 3, cases=[CASE], workers=1, fmu_dir=fmu_build,
                       out=tmp_path / "api")
    assert (result.out_dir / "samples.csv").read_bytes() == \
        (tmp_path / "cli" / f"{SCENARIO}-sweep" / "samples.csv").read_bytes()
    assert result.summary["failed_runs"] == 0 and result.summary["samples"] == 3


def test_reproduce_writes_the_same_results_from_both_sides(fmu_build, tmp_path):
    assert cli.main(["reproduce", "--no-build", "--only", SCENARIO, "--jobs", "1", "--fmu-dir", str(fmu_build),
                     "--out", str(tmp_path / "cli")]) == 0
    done = api.reproduce(tmp_path / "api", fmu_dir=fmu_build, only=[SCENARIO], jobs=1, build=False)
    assert done.report == tmp_path / "api" / "report.md" and done.build_seconds is None
    for path in sorted((tmp_path / "api" / SCENARIO).glob("*.csv")):
        assert path.read_bytes() == (tmp_path / "cli" / SCENARIO / path.name).read_bytes(), path.name
    assert [c.agrees for c in done.runs[0].claims] == [True] * len(done.runs[0].claims)


def test_export_ssp_writes_the_same_package_from_both_sides(fmu_build, tmp_path):
    assert cli.main(["export-ssp", SCENARIO, "-o", str(tmp_path / "cli.ssp"), "--case", CASE,
                     "--fmu-dir", str(fmu_build)]) == 0
    done = api.export_ssp(SCENARIO, tmp_path / "api.ssp", case=CASE, fmu_dir=fmu_build)
    assert done.case.name == CASE and done.path == tmp_path / "api.ssp"
    assert done.path.read_bytes() == (tmp_path / "cli.ssp").read_bytes()


def test_build_writes_the_same_fmu_from_both_sides(tmp_path):
    assert cli.main(["build", "Reference", "--flavor", "native", "--fmi", "2", "--dest", str(tmp_path / "cli")]) == 0
    [path] = api.build(["Reference"], flavor="native", fmi=(2,), dest=tmp_path / "api")
    assert path == tmp_path / "api" / "Reference.fmu"
    assert path.read_bytes() == (tmp_path / "cli" / "Reference.fmu").read_bytes()  # reproducible builds


def test_validate_finds_the_same_from_both_sides(fmu_build, capsys):
    found = api.validate(fmu_build, flavor="native", no_scenarios=True, fmus=["Reference", "PiController"])
    assert found.problems == [] and found.fmus == ["PiController", "Reference"] and found.scenarios == []
    assert cli.main(["validate", "--fmu-dir", str(fmu_build), "--flavor", "native", "--no-scenarios",
                     "--fmu", "Reference", "PiController"]) == 0
    assert "checked 2 FMUs and 0 scenarios in native flavor: 0 problem(s)" in capsys.readouterr().out


def test_references_writes_the_same_files_from_both_sides(fmu_build, tmp_path, monkeypatch):
    """Into a copy of one FMU's reference folder: the committed references are never touched."""
    from tcpa_fmi.orchestration import validation

    sources = tmp_path / "fmus"
    shutil.copytree(REPO / "fmus" / "Reference", sources / "Reference")
    monkeypatch.setattr("tcpa_fmi.locations.fmu_sources_dir", lambda: sources)
    monkeypatch.setattr(validation, "fmu_names", lambda folder: ["Reference"])
    written = api.references(fmu_build, no_scenarios=True)
    first = {p.name: p.read_bytes() for p in written["Reference"]}
    assert first and all(p.parent == sources / "Reference" for p in written["Reference"])
    assert cli.main(["references", "--fmu-dir", str(fmu_build), "--no-scenarios"]) == 0
    assert {p.name: p.read_bytes() for p in written["Reference"]} == first
    assert (REPO / "fmus" / "Reference").is_dir()


def test_list_shows_what_the_api_finds(fmu_build, capsys):
    found = api.listing(fmu_build)
    assert SCENARIO in [s.id for s in found.scenarios]
    assert found.fmus["Reference"]["native FMI 2.0"] is True and found.build == fmu_build
    assert cli.main(["list", "--fmu-dir", str(fmu_build)]) == 0
    out = capsys.readouterr().out
    assert all(s.id in out for s in found.scenarios) and "Reference" in out


def test_identify_writes_the_same_preset_from_both_sides(tmp_path):
    from tcpa_fmi.presets import load_preset

    rng = np.random.default_rng(4)
    t = np.arange(0.0, 120.0, 0.01)
    v = np.where((t % 40.0) < 20.0, 6.0, 2.0)
    y = np.zeros_like(t)
    for k in range(1, len(t)):  # b0 / (s + a0) with a0 = 0.14 1/s, b0 = 0.09 %/(V^2 s), forward Euler at 10 ms
        y[k] = y[k - 1] + 0.01 * (-0.14 * y[k - 1] + 0.09 * v[k - 1] ** 2)
    y += rng.normal(0.0, 0.01, len(t))
    data = tmp_path / "bench.csv"
    np.savetxt(data, np.column_stack([t, v, y]), delimiter=",", header="time,v,y", comments="", fmt="%.9g")
    assert cli.main(["identify", str(data), "--order", "1", "--out", str(tmp_path / "cli.toml"),
                     "--plot", str(tmp_path / "cli.png")]) == 0
    result = api.identify(data, 1, out=tmp_path / "api.toml", plot=tmp_path / "api.png")
    assert load_preset(tmp_path / "api.toml", "plant") == load_preset(tmp_path / "cli.toml", "plant")
    assert load_preset(result.preset, "plant")["a0"] == pytest.approx(0.14, rel=0.05)


def test_identify_checks_the_columns_on_both_sides(tmp_path, capsys):
    from tcpa_fmi.identification.data import IdentificationDataError

    with pytest.raises(IdentificationDataError) as caught:
        api.identify(tmp_path / "none.csv", 1, columns={"u": "plant.u"})
    assert cli.main(["identify", str(tmp_path / "none.csv"), "--order", "1", "--column", "u=plant.u"]) == 2
    assert f"tcpa-fmi: error: {caught.value}" in capsys.readouterr().err
