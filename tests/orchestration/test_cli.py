"""The ``tcpa-fmi`` command line: exit codes, error messages, result layout, interrupted runs."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

import tcpa_fmi.orchestration.results
from tcpa_fmi.orchestration import cli

SMALL = textwrap.dedent("""
    id = "small"
    title = "Small PI step for CLI tests"
    stop_time = 2.0
    step_size = 0.001
    connections = [
        ["reference.r", "controller.r"],
        ["plant.y", "controller.y"],
        ["controller.v", "plant.v"],
    ]
    record = ["controller.u"]

    [components.reference]
    fmu = "Reference"
    preset = "ch3_2"
    parameters = { kind = "step", start_time = 0.5, offset = 0.0, amplitude = 1.0 }

    [components.controller]
    fmu = "PiController"
    preset = "ch3_2"

    [components.plant]
    fmu = "TcpaPlant"
    preset = "ch3_2"

    [axes.controller]
    PI = { "controller.anti_windup" = false }
    PI-AW = { "controller.anti_windup" = true }

    [metrics]
    output = "plant.y"
    reference = "reference.r"
    window = [0.0, 2.0]

    [[claims]]
    thesis = "PI-AW overshoot below 50 %"
    metric = "overshoot_pct"
    where = { controller = "PI-AW" }
    check = "below"
    bound = 50.0

    [[figures]]
    name = "step"
    facet = "controller"
    panels = [{ ylabel = "y [%]", signals = ["plant.y", "reference.r"], styles = ["-", "--"] }]
""")
CASES = ["controller-PI", "controller-PI-AW"]
STANDARD = {"overshoot_pct", "rmse", "rise_time_s", "settling_time_s", "max_error"}


@pytest.fixture
def small(tmp_path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(SMALL, encoding="utf-8")
    return path


def run_cli(scenario: Path, fmu_dir: Path, out: Path, *extra: str) -> int:
    return cli.main(["run", str(scenario), "--fmu-dir", str(fmu_dir), "--out", str(out), *extra])


def test_run_writes_the_documented_layout(small, fmu_dir, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(small, fmu_dir, out) == 0
    folder = out / "small"
    for case in CASES:
        data = read_csv(str(folder / f"{case}.csv"))
        assert data.dtype.names[0] == "time"
        assert set(data.dtype.names[1:]) >= {"plant.y", "reference.r", "controller.v", "controller.u"}
        assert all(name.count(".") == 1 for name in data.dtype.names[1:])
        np.testing.assert_array_equal(data["time"], np.arange(2001) * 0.001)
        assert data["plant.y"][-1] > 0.5
    entries = json.loads((folder / "metrics.json").read_text())
    assert isinstance(entries, list) and [e["case"] for e in entries] == CASES
    for entry in entries:
        assert entry["controller"] in ("PI", "PI-AW")
        assert set(entry["metrics"]) >= STANDARD
    assert (folder / "step_PI.png").is_file() and (folder / "step_PI-AW.png").is_file()
    assert (folder / "step_PI.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    assert "| metric | thesis claim | this run | agrees? |" in report
    assert not list(out.rglob("*.partial"))


def test_set_override_changes_the_result(small, fmu_dir, tmp_path):
    assert run_cli(small, fmu_dir, tmp_path / "a") == 0
    assert run_cli(small, fmu_dir, tmp_path / "b", "--set", "controller.Kp=40") == 0
    a = read_csv(str(tmp_path / "a" / "small" / "controller-PI.csv"))
    b = read_csv(str(tmp_path / "b" / "small" / "controller-PI.csv"))
    k = int(np.searchsorted(a["time"], 0.5))
    # at the step u_c = Kp e: 80 * 1 vs 40 * 1
    assert a["controller.u"][k] == pytest.approx(80.0)
    assert b["controller.u"][k] == pytest.approx(40.0)
    assert np.abs(a["plant.y"] - b["plant.y"]).max() > 1e-3


MALFORMED = {
    "unknown-fmu": (('fmu = "TcpaPlant"', 'fmu = "NoSuchFmu"'), ["components.plant.fmu", "NoSuchFmu"]),
    "unknown-variable": (('["controller.v", "plant.v"]', '["controller.v", "plant.nope"]'),
                         ["connections[2]", "plant.nope"]),
    "negative-step": (("step_size = 0.001", "step_size = -0.001"), ["step_size", "-0.001"]),
    "missing-stop_time": (("stop_time = 2.0\n", ""), ["stop_time", "missing"]),
    "misplaced-connections": (
        ('record = ["controller.u"]\n', 'record = ["controller.u"]\n[components.extra]\nfmu = "TcpaPlant"\n'
                                        'connections = [["plant.y", "controller.y"]]\n'),
        ["components.extra.connections", "plant.y"]),
}


@pytest.mark.parametrize("kind", list(MALFORMED), ids=list(MALFORMED))
def test_malformed_scenario_exits_2_naming_file_field_and_value(kind, fmu_dir, tmp_path, capsys):
    (old, new), expected = MALFORMED[kind]
    assert old in SMALL
    path = tmp_path / f"bad_{kind}.toml"
    path.write_text(SMALL.replace(old, new, 1), encoding="utf-8")
    code = run_cli(path, fmu_dir, tmp_path / "out")
    err = capsys.readouterr().err
    assert code == 2, err
    assert str(path) in err, err
    for text in expected:
        assert text in err, (text, err)
    assert not (tmp_path / "out" / "small" / "metrics.json").exists()


def test_unknown_scenario_id_exits_2(fmu_dir, tmp_path, capsys):
    assert cli.main(["run", "no_such_scenario", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path)]) == 2
    assert "no_such_scenario" in capsys.readouterr().err


def test_bad_override_exits_2(small, fmu_dir, tmp_path, capsys):
    assert run_cli(small, fmu_dir, tmp_path, "--set", "controller.nope=1") == 2
    assert "controller.nope" in capsys.readouterr().err


@pytest.mark.parametrize("option, words", [
    ("controller.Kp=abc", "--set controller.Kp=abc: 'abc' is not a Real (PiController.Kp)"),
    ("controller.anti_windup=2", "--set controller.anti_windup=2.0: 2.0 is not a Boolean (PiController.anti_windup)"),
    ("nosuch.Kp=1", "--set nosuch.Kp=1.0: unknown component 'nosuch' of scenario small ("),
], ids=["text_for_a_real", "number_for_a_boolean", "unknown_component"])
def test_bad_set_exits_2_naming_the_option_and_the_value(small, fmu_dir, tmp_path, capsys, option, words):
    assert run_cli(small, fmu_dir, tmp_path, "--set", option) == 2
    err = capsys.readouterr().err
    assert f"tcpa-fmi: error: {words}" in err
    if option.startswith("nosuch."):
        assert "small.toml; have: reference, controller, plant)" in err
    assert "interfaces" not in err and "Traceback" not in err
    assert not list(tmp_path.rglob("*.csv"))


def _failing_writer(monkeypatch, fail_at: int, error: BaseException) -> list:
    """Make the CSV writer (the C writer of the loop library, 500 rows a call) raise ``error`` after its
    ``fail_at``-th call has formatted its rows; return the list of calls."""
    real = tcpa_fmi.orchestration.results._c_writer()
    assert real is not None, "the C CSV writer is what runs"
    calls = []

    def format_rows(*args):
        calls.append(args)
        if len(calls) == fail_at:
            raise error
        return real(*args)

    monkeypatch.setattr(tcpa_fmi.orchestration.results, "_c_writer", lambda: format_rows)
    monkeypatch.setattr(tcpa_fmi.orchestration.results, "ROWS_PER_CHUNK", 500)
    return calls


def test_interrupted_run_leaves_no_result_that_looks_complete(small, fmu_dir, tmp_path, monkeypatch):
    # 2001 rows a case: 5 calls each; the 8th call is the second case's third chunk, 1000 rows written, when the
    # user presses Ctrl-C
    calls = _failing_writer(monkeypatch, 8, KeyboardInterrupt())
    out = tmp_path / "out"
    assert run_cli(small, fmu_dir, out) == 130
    folder = out / "small"
    assert len(calls) == 8
    assert (folder / f"{CASES[0]}.csv").is_file()  # the complete first case is kept
    assert len(read_csv(str(folder / f"{CASES[0]}.csv"))) == 2001
    assert not (folder / f"{CASES[1]}.csv").exists()
    assert not list(out.rglob("*.partial"))
    assert not (folder / "metrics.json").exists()
    assert not (out / "report.md").exists()


def test_failure_while_writing_leaves_no_partial_file(small, fmu_dir, tmp_path, monkeypatch):
    _failing_writer(monkeypatch, 2, OSError("disk full"))  # the first case's header and 500 rows written
    out = tmp_path / "out"
    with pytest.raises(OSError):
        run_cli(small, fmu_dir, out)
    assert not list(out.rglob("*.csv")) and not list(out.rglob("*.partial"))
    assert not (out / "small" / "metrics.json").exists()


def test_console_script_exit_codes(small, fmu_dir, tmp_path):
    script = str(Path(sys.executable).parent / "tcpa-fmi")  # the console script of this venv
    ok = subprocess.run([script, "run", str(small), "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "out")],
                        capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "out" / "small" / "metrics.json").is_file()
    bad = small.with_name("bad.toml")
    bad.write_text(SMALL.replace("step_size = 0.001", "step_size = -1.0"), encoding="utf-8")
    failed = subprocess.run([script, "run", str(bad), "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "x")],
                            capture_output=True, text=True, timeout=300)
    assert failed.returncode == 2
    assert "step_size" in failed.stderr and str(bad) in failed.stderr
    usage = subprocess.run([script, "run"], capture_output=True, text=True, timeout=300)
    assert usage.returncode == 2
