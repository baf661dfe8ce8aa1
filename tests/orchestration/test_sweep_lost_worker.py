"""A sweep loses nothing when it loses a worker or its command: every sample, a ``samples.parquet`` with every run
exactly once and equal to an uninterrupted run's, and a ``samples.csv`` byte-identical to an uninterrupted
LocalCluster run of the same seed.

- On ``dask scheduler`` + 2 ``dask worker --no-nanny`` processes, one worker SIGKILLed mid-sweep: Dask
  reschedules the batches it held; each batch is a pure function of the sweep and is handled (stored,
  counted) once.
- ``tcpa-fmi sweep`` stopped by SIGINT keeps the batches it completed; ``--resume`` runs the others.
- A LocalCluster sweep of hundreds of short runs interrupted by SIGINT at half and resumed: the same Parquet rows
  as the uninterrupted run, and its ``samples.csv`` the same values.
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import time
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.sweeps import SweepSpec, on_dask, parse_varies, run_serial, run_sweep
from tests.orchestration.test_sweep import STEP, free_port, stop

SAMPLES = 100
SEED = 5
SLOW_SAMPLES = 24
"""Samples of the SIGINT test, whose scenario runs 200 s (about 0.4 s per sample): the command is still running
when its first batch lands, however fast the machine."""
VARY = ("plant.b0=pct:20", "plant.a0=pct:20")


def write_step_scenario(folder: Path, stop_time: float) -> Path:
    """The sweep tests' two-case scenario, run to ``stop_time`` [s] (its metrics' window with it)."""
    path = folder / "sweep_step.toml"
    path.write_text(STEP.replace("stop_time = 3.0", f"stop_time = {stop_time}")
                    .replace("window = [0.0, 3.0]", f"window = [0.0, {stop_time}]"), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory) -> Path:
    """The scenario 20 s long: about 40 ms of native runs per sample."""
    return write_step_scenario(tmp_path_factory.mktemp("lost_worker_scenario"), 20.0)


@pytest.fixture(scope="module")
def slow_scenario_file(tmp_path_factory) -> Path:
    """The scenario 200 s long, for the SIGINT test."""
    return write_step_scenario(tmp_path_factory.mktemp("sigint_scenario"), 200.0)


@pytest.fixture(scope="module")
def slow_reference(design_fmus, slow_scenario_file, tmp_path_factory):
    """The SIGINT test's sweep, uninterrupted (in this process: the executors give the same bytes)."""
    spec = SweepSpec(load_scenario(slow_scenario_file), parse_varies(list(VARY)), SLOW_SAMPLES, SEED)
    return run_sweep(spec, design_fmus, tmp_path_factory.mktemp("serial"), executor=run_serial)


def spec_of(scenario_file: Path) -> SweepSpec:
    return SweepSpec(load_scenario(scenario_file), parse_varies(list(VARY)), SAMPLES, SEED)


@pytest.fixture
def cluster(tmp_path):
    """A ``dask scheduler`` on a free port and two one-thread ``dask worker --no-nanny`` processes, dashboards
    off, in ``tmp_path``; yields (address, worker processes); every process is stopped in teardown."""
    from distributed import Client

    dask = Path(sys.executable).with_name("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                   "--no-dashboard"], **quiet)]
    try:
        workers = [subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--no-nanny",
                                     "--no-dashboard", "--local-directory", str(tmp_path / f"worker{i}")], **quiet)
                   for i in range(2)]
        processes += workers
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for process in reversed(processes):
            if process.poll() is None:
                stop(process)


@pytest.fixture(scope="module")
def reference(design_fmus, scenario_file, tmp_path_factory):
    """The sweep, uninterrupted, on a LocalCluster of two workers."""
    return run_sweep(spec_of(scenario_file), design_fmus, tmp_path_factory.mktemp("local"),
                     executor=on_dask(workers=2))


def test_a_worker_killed_mid_sweep_loses_no_sample(design_fmus, scenario_file, reference, cluster, tmp_path):
    address, workers = cluster
    killed = workers[0]
    progress = []

    def kill_after_the_first_batches(done: int, total: int) -> None:
        progress.append(done)
        if done and killed.poll() is None:
            os.kill(killed.pid, signal.SIGKILL)
            killed.wait(timeout=10)
            progress.append("killed")

    result = run_sweep(spec_of(scenario_file), design_fmus, tmp_path / "remote", executor=on_dask(address),
                       progress=kill_after_the_first_batches)
    assert killed.returncode == -signal.SIGKILL and workers[1].poll() is None
    at_kill = progress[progress.index("killed") - 1]
    assert 0 < at_kill < SAMPLES, "the worker must die with batches still to run"
    counts = [p for p in progress if p != "killed"]
    # every batch handled exactly once: one progress call per batch, each adding its samples, ending at all of them
    assert counts == sorted(counts) and len(set(counts)) == len(counts) and counts[-1] == SAMPLES
    assert len(counts) == 1 + len(list((result.out_dir / "parts").glob("batch-*.parquet")))
    assert_every_run_once(result.out_dir / "samples.parquet", SAMPLES, 2)
    assert not any(r["error"] for r in result.rows)
    assert same_table(pq.read_table(result.samples), pq.read_table(reference.samples))
    assert (result.out_dir / "samples.csv").read_bytes() == (reference.out_dir / "samples.csv").read_bytes()


def same_table(a, b) -> bool:
    """Equal schemas and values, NaN equal to NaN (pyarrow's ``equals`` holds NaN unequal to itself)."""
    return a.schema == b.schema and json.dumps(a.to_pydict()) == json.dumps(b.to_pydict())


def assert_every_run_once(samples: Path, n_samples: int, n_cases: int) -> None:
    """``samples.parquet`` holds each (sample, case) of the sweep exactly once, in sample order."""
    table = pq.read_table(samples, columns=["sample", "case"])
    pairs = list(zip(table.column("sample").to_pylist(), table.column("case").to_pylist()))
    assert len(pairs) == len(set(pairs)) == n_samples * n_cases
    assert [s for s, _ in pairs] == [i for i in range(n_samples) for _ in range(n_cases)]


def test_sweep_command_stopped_by_sigint_resumes_to_the_same_samples(design_fmus, slow_scenario_file, slow_reference,
                                                                     tmp_path):
    command = [str(Path(sys.executable).with_name("tcpa-fmi")), "sweep", str(slow_scenario_file),
               *(a for v in VARY for a in ("--vary", v)), "--samples", str(SLOW_SAMPLES), "--seed", str(SEED),
               "--workers", "2", "--fmu-dir", str(design_fmus), "--out", str(tmp_path)]
    folder = tmp_path / "sweep_step-sweep"
    # SIGINT's default disposition in the child: a shell's background job (as CI may run this suite in) inherits
    # SIGINT ignored, and Python then installs no KeyboardInterrupt handler
    running = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not list(folder.glob("parts/batch-*.parquet")) and running.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        running.send_signal(signal.SIGINT)
        _, err = running.communicate(timeout=60)
    finally:
        if running.poll() is None:
            running.kill()
            running.wait()
    assert running.returncode == 130 and "interrupted" in err, err[-2000:]
    kept = len(list(folder.glob("parts/batch-*.parquet")))
    batches = math.ceil(SLOW_SAMPLES / json.loads((folder / "sweep.json").read_text())["batch_size"])
    assert 0 < kept < batches and not (folder / "samples.csv").exists()

    resumed = subprocess.run([*command, "--resume"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"({batches - kept} batches run now)" in " ".join(resumed.stdout.split())
    assert (folder / "samples.csv").read_bytes() == (slow_reference.out_dir / "samples.csv").read_bytes()
    assert_every_run_once(folder / "samples.parquet", SLOW_SAMPLES, 2)
    assert same_table(pq.read_table(folder / "samples.parquet"), pq.read_table(slow_reference.samples))


SHORT_SAMPLES = 300
"""Samples of the half-way SIGINT test: 600 runs of the 3 s scenario (about 3,000 steps each)."""


@pytest.fixture(scope="module")
def short_scenario_file(tmp_path_factory) -> Path:
    return write_step_scenario(tmp_path_factory.mktemp("short_scenario"), 3.0)


def short_spec(path: Path) -> SweepSpec:
    # Kp < 0 in about a tenth of the samples: failed runs, whose rows must survive the interruption too
    return SweepSpec(load_scenario(path), parse_varies(["plant.b0=pct:20", "controller.Kp=uniform:-10,100"]),
                     SHORT_SAMPLES, SEED)


def test_sweep_stopped_by_sigint_at_half_resumes_to_every_run_once(design_fmus, short_scenario_file, tmp_path):
    reference = run_sweep(short_spec(short_scenario_file), design_fmus, tmp_path / "reference", executor=run_serial)
    seen = []

    def sigint_at_half(done: int, total: int) -> None:
        seen.append(done)
        if done >= total // 2 and "sent" not in seen:
            seen.append("sent")
            os.kill(os.getpid(), signal.SIGINT)  # the signal Ctrl-C sends; Python raises KeyboardInterrupt here

    with pytest.raises(KeyboardInterrupt):
        run_sweep(short_spec(short_scenario_file), design_fmus, tmp_path, executor=on_dask(workers=2),
                  progress=sigint_at_half)
    folder = tmp_path / "sweep_step-sweep"
    batches = math.ceil(SHORT_SAMPLES / json.loads((folder / "sweep.json").read_text())["batch_size"])
    kept = len(list(folder.glob("parts/batch-*.parquet")))
    assert batches // 2 <= kept < batches and not (folder / "samples.parquet").exists()

    resumed = run_sweep(short_spec(short_scenario_file), design_fmus, tmp_path, executor=on_dask(workers=2),
                        resume=True)
    assert resumed.ran_batches == batches - kept
    assert_every_run_once(resumed.samples, SHORT_SAMPLES, 2)
    table = pq.read_table(resumed.samples)
    assert same_table(table, pq.read_table(reference.samples))
    failed = [e for e in table.column("error").to_pylist() if e]
    assert 0 < len(failed) < table.num_rows  # the sweep has failed runs, and they are kept
    assert (folder / "samples.csv").read_bytes() == (reference.out_dir / "samples.csv").read_bytes()
    # CSV and Parquet agree value for value: numbers exactly (17 digits), empty cell for a missing metric
    with (folder / "samples.csv").open(newline="", encoding="utf-8") as f:
        lines = list(csv.reader(f))
    assert lines[0] == table.column_names and len(lines) == 1 + table.num_rows
    data = table.to_pydict()
    for i, line in enumerate(lines[1:]):
        for name, cell in zip(lines[0], line):
            value = data[name][i]
            if name == "error":
                assert cell == " ".join(value.split())
            elif value is None or (isinstance(value, float) and math.isnan(value)):
                assert cell == ""
            elif isinstance(value, float):
                assert float(cell) == value
            else:
                assert cell == str(value)
