"""``tcpa-fmi pil``: one component on QEMU's emulated board, the rest on the host, frames over the board's UART.

All marked slow (QEMU). Horizons are shortened to keep the tests short: 2 s of ch3_2_step (2001 points; the
6 % step at 1 s, the controller saturated at 100 % and back) and 5.5 s of ch3_3_dob (its step at 5 s moves the observer's d_hat; no event before 45 s).

- PIL results equal ``tcpa_fmi.run``'s CSV rows bit for bit (plant.y, controller.u and every recorded column),
  the PI-AW case on the Cortex-M7 and a PI+DOB case on the Cortex-M4F;
- the CLI writes the case CSV as ``run`` does (the same bytes as run's first rows) and prints the round trips;
- faults, each an error naming the point within the timeout, no result file written: the emulator killed
  mid-run, a frame the board corrupts (a build that flips a byte of its answer at point k), a board that stops
  answering at point k, a board that resets at point k; bad requests exit 2.
"""

from __future__ import annotations

import csv
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from tests.orchestration.test_deploy import qemu_or_skip

PI_CASE = "controller-PI-AW_amplitude-6"
DOB_CASE = "controller-PI+DOB_amplitude-2"


def run_rows(scenario: str, case: str, out: Path, fmu_dir: Path) -> list[list[str]]:
    import tcpa_fmi

    tcpa_fmi.run(scenario, cases=[case], out=out, fmu_dir=fmu_dir)
    with open(out / scenario / f"{case}.csv", newline="") as f:
        return list(csv.reader(f))


def assert_bit_for_bit(result: np.ndarray, rows: list[list[str]]) -> None:
    header, body = rows[0], rows[1:len(result) + 1]
    assert len(body) == len(result)
    for j, name in enumerate(header):
        theirs = np.array([float(r[j]) for r in body])
        ours = result[name]
        differ = np.flatnonzero(ours.view(np.uint64) != theirs.view(np.uint64))
        assert not len(differ), f"{name}: {len(differ)} points differ, first at row {differ[0]}"


@pytest.mark.slow
def test_pil_pi_aw_on_the_m7_equals_run_bit_for_bit(native_fmu_dir, tmp_path):
    from tcpa_fmi.orchestration.deploy.pil import pil

    qemu_or_skip()
    rows = run_rows("ch3_2_step", PI_CASE, tmp_path / "run", native_fmu_dir)
    done = pil("ch3_2_step", "controller", "cortex-m7", cases=[PI_CASE], fmu_dir=native_fmu_dir, stop_time=2.0)
    result = done.cases[0].result
    assert len(result) == 2001
    assert_bit_for_bit(result, rows)
    assert result["controller.u"].max() == 100.0 and result["plant.y"].max() > 3.0, "the step did not act"
    trips = done.cases[0].round_trips
    assert trips["steps"] == 2001 and 0 < trips["median"] <= trips["p99"] <= trips["max"] < 5.0


@pytest.mark.slow
def test_pil_dob_on_the_m4f_equals_run_bit_for_bit_through_the_cli(native_fmu_dir, tmp_path, capsys):
    from tcpa_fmi.orchestration.cli import main

    qemu_or_skip()
    rows = run_rows("ch3_3_dob", DOB_CASE, tmp_path / "run", native_fmu_dir)
    code = main(["pil", "ch3_3_dob", "--component", "controller", "--target", "cortex-m4f", "--case", DOB_CASE,
                 "--stop-time", "5.5", "--out", str(tmp_path / "pil"), "--fmu-dir", str(native_fmu_dir)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert f"| {DOB_CASE} | 5501 |" in printed and "median" in printed
    ours = (tmp_path / "pil" / "ch3_3_dob" / f"{DOB_CASE}.csv").read_text().splitlines()
    theirs = (tmp_path / "run" / "ch3_3_dob" / f"{DOB_CASE}.csv").read_text().splitlines()
    assert ours == theirs[:5502], "the PIL CSV is not run's first 5501 rows, byte for byte"
    assert not (tmp_path / "pil" / "ch3_3_dob" / "metrics.json").exists(), "metrics of a shortened horizon"
    assert any(float(r[rows[0].index("controller.d_hat")]) != 0.0 for r in rows[1:5502]), "the observer slept"


def fault(native_fmu_dir, tmp_path, **options):
    from tcpa_fmi.orchestration.deploy.pil import pil

    begin = time.monotonic()
    with pytest.raises(Exception) as raised:
        pil("ch3_2_step", "controller", "cortex-m7", cases=[PI_CASE], fmu_dir=native_fmu_dir, stop_time=2.0,
            out=tmp_path / "out", timeout=2.0, figures=False, **options)
    assert not (tmp_path / "out").exists(), "a failed PIL run wrote results"
    return raised.value, time.monotonic() - begin


@pytest.mark.slow
def test_pil_faults_are_errors_naming_the_point_within_the_timeout(native_fmu_dir, tmp_path):
    from tcpa_fmi.errors import EXIT_FAILED
    from tcpa_fmi.orchestration.deploy.pil import (BadFrameError, BoardClosedError, BoardTimeoutError,
                                                   PilError, TargetResetError)

    qemu_or_skip()
    error, _ = fault(native_fmu_dir, tmp_path, defines=("-DPIL_CORRUPT_AT=20",))
    assert isinstance(error, BadFrameError) and "point 20 " in str(error) and "checksum" in str(error), error
    error, took = fault(native_fmu_dir, tmp_path, defines=("-DPIL_STALL_AT=30",))
    assert isinstance(error, BoardTimeoutError) and "point 30 " in str(error) and "within 2 s" in str(error), error
    assert took < 60.0
    error, _ = fault(native_fmu_dir, tmp_path, defines=("-DPIL_RESET_AT=40",))
    assert isinstance(error, (TargetResetError, BoardClosedError)) and "point 40 " in str(error), error
    boards = []

    def kill_at_50(k):
        if k == 50:
            os.kill(boards[0], signal.SIGKILL)

    from tcpa_fmi.orchestration.deploy import pil as pil_module

    start = pil_module.Board.start

    def remember(self):
        started = start(self)
        boards.append(self.process.pid)
        return started

    pil_module.Board.start = remember
    try:
        error, took = fault(native_fmu_dir, tmp_path, after_step=kill_at_50)
    finally:
        pil_module.Board.start = start
    assert isinstance(error, BoardClosedError) and "point 51 " in str(error) and "exited with -9" in str(error), error
    assert took < 60.0
    assert all(isinstance(e, PilError) and e.exit_code == EXIT_FAILED
               for e in (BadFrameError("x"), BoardTimeoutError("x"), TargetResetError("x"), BoardClosedError("x")))


def test_pil_refuses_bad_requests(tmp_path, capsys):
    from tcpa_fmi.orchestration.cli import main

    assert main(["pil", "ch3_2_step", "--component", "plantx", "--target", "cortex-m7",
                 "--out", str(tmp_path / "o")]) == 2
    assert "no such component" in capsys.readouterr().err
    assert main(["pil", "ch3_2_step", "--component", "controller", "--target", "cortex-m7", "--stop-time", "99",
                 "--out", str(tmp_path / "o")]) == 2
    assert "--stop-time" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_walk_through_from_a_bench_record_to_the_designed_controller_on_the_board(native_fmu_dir, tmp_path,
                                                                                   monkeypatch, capsys):
    """docs/rig.md's walk-through: a pulse record of an actuator that is no thesis preset, identified, its PI-AW
    designed, deployed for the M7 and run in the loop on the board: the CSV equals ``run``'s rows with the same
    presets byte for byte."""
    import runpy

    from tcpa_fmi.orchestration.cli import main

    qemu_or_skip()
    monkeypatch.chdir(tmp_path)
    record = runpy.run_path(str(Path(__file__).resolve().parents[2] / "docs" / "own_actuator_record.py"))
    record["record"]("bench.csv")
    case = "controller-PI-AW_amplitude-1"
    presets = ["--preset", "plant=plant.toml", "--preset", "controller=ctrl.toml"]
    for argv in (["identify", "bench.csv", "--order", "1", "--out", "plant.toml"],
                 ["design", "plant.toml", "--controller", "pi-aw", "-o", "ctrl.toml", "--fmu-dir", str(native_fmu_dir)],
                 ["deploy", "ctrl.toml", "--target", "cortex-m7", "-o", "ctrl_m7"],
                 ["run", "ch3_2_step", *presets, "--out", "run", "--fmu-dir", str(native_fmu_dir)],
                 ["pil", "ch3_2_step", "--target", "cortex-m7", "--case", case, *presets, "--stop-time", "2",
                  "--out", "pil", "--fmu-dir", str(native_fmu_dir)]):
        assert main(argv) == 0, (argv, capsys.readouterr())
    assert (tmp_path / "ctrl_m7" / "model.c").is_file()
    ours = (tmp_path / "pil" / "ch3_2_step" / f"{case}.csv").read_text().splitlines()
    theirs = (tmp_path / "run" / "ch3_2_step" / f"{case}.csv").read_text().splitlines()
    assert len(ours) == 2002 and ours == theirs[:2002]
    thesis = (Path(__file__).resolve().parents[2] / "orchestration" / "reference_results" / "ch3_2_step"
              / f"{case}.csv").read_text().splitlines()
    assert ours[1:2002] != thesis[1:2002], "the designed controller on the board is the thesis's"


@pytest.mark.slow
def test_pil_realtime_paces_the_board_loop_and_reports_its_lateness(native_fmu_dir, tmp_path):
    """``pil --realtime`` (the rig's rehearsal): 0.5 s of ch3_2_step at rtf 0.25 take 2 s of wall time within
    2 %, the lateness of every point is reported, and the results stay run's bit for bit."""
    from tcpa_fmi.orchestration.deploy.pil import pil

    qemu_or_skip()
    rows = run_rows("ch3_2_step", PI_CASE, tmp_path / "run", native_fmu_dir)
    done = pil("ch3_2_step", "controller", "cortex-m7", cases=[PI_CASE], fmu_dir=native_fmu_dir, stop_time=0.5,
               realtime=True, rtf=0.25)
    case = done.cases[0]
    assert_bit_for_bit(case.result, rows)
    wall = (len(case.result) - 1) / case.steps_per_second
    assert abs(wall - 2.0) < 0.02 * 2.0, wall
    late = case.lateness
    assert late["points"] == 501 and 0.0 <= late["p50"] <= late["p99"] <= late["max"]
