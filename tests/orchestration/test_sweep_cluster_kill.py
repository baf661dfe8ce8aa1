"""``tcpa-fmi sweep --scheduler`` on what a cluster user runs, ``dask scheduler --scheduler-file`` and two ``dask
worker --nthreads 1 --nworkers 1 --no-nanny`` processes, loses nothing when one worker is SIGKILLed mid-sweep:
nothing restarts it, the surviving worker runs the batches it took with it, and ``samples.parquet`` holds every
run exactly once, equal to the uninterrupted sweep's rows on the same cluster.  Marked slow: two commands of
2,000 runs each besides the cluster's start (about 30 s on two cores).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tests.orchestration.test_sweep import stop
from tests.orchestration.test_sweep_lost_worker import (
    VARY,
    assert_every_run_once,
    same_table,
    write_step_scenario,
)

pytestmark = pytest.mark.slow

SAMPLES = 1000
"""Samples of the two-case 2 s scenario: 2,000 runs of 2,000 steps, in batches of 50 ms of runs (about 6)."""
SEED = 3
BIN = Path(sys.executable).parent


@pytest.fixture
def cli_cluster(tmp_path):
    """``dask scheduler`` on a free port (port 0, ``--scheduler-file``) and two one-thread ``dask worker
    --no-nanny`` processes; yields (address, worker processes); every process is stopped in teardown, whatever
    the test did."""
    from distributed import Client

    scheduler_file = tmp_path / "scheduler.json"
    logs = []
    processes = []

    def start(name: str, *args: str) -> subprocess.Popen:
        log = (tmp_path / f"{name}.log").open("wb")
        logs.append(log)
        processes.append(subprocess.Popen([str(BIN / "dask"), *args], stdout=log, stderr=subprocess.STDOUT,
                                          cwd=tmp_path))
        return processes[-1]

    try:
        scheduler = start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                          "--scheduler-file", str(scheduler_file))
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert scheduler.poll() is None and time.monotonic() < deadline, \
                (tmp_path / "scheduler.log").read_text(errors="replace")[-2000:]
            time.sleep(0.05)
        time.sleep(0.1)
        workers = [start(f"worker{i}", "worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1",
                         "--nworkers", "1", "--no-nanny", "--no-dashboard", "--local-directory",
                         str(tmp_path / f"worker{i}")) for i in range(2)]
        address = json.loads(scheduler_file.read_text())["address"]
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            assert sorted(client.run(os.getpid).values()) == sorted(w.pid for w in workers)
        yield address, workers
    finally:
        for process in reversed(processes):
            if process.poll() is None:
                stop(process)
        for log in logs:
            log.close()


def sweep_command(scenario: Path, address: str, fmu_dir: Path, out: Path) -> list[str]:
    return [str(BIN / "tcpa-fmi"), "sweep", str(scenario), *(a for v in VARY for a in ("--vary", v)),
            "--samples", str(SAMPLES), "--seed", str(SEED), "--scheduler", address, "--fmu-dir", str(fmu_dir),
            "--out", str(out)]


def test_cli_sweep_on_a_dask_worker_cluster_loses_no_run_when_a_worker_is_killed(design_fmus, cli_cluster,
                                                                                  tmp_path):
    from distributed import Client

    address, workers = cli_cluster
    scenario = write_step_scenario(tmp_path, 2.0)
    reference = subprocess.run(sweep_command(scenario, address, design_fmus, tmp_path / "reference"), cwd=tmp_path,
                               capture_output=True, text=True, timeout=300, check=False)
    assert reference.returncode == 0, reference.stderr[-2000:]

    folder = tmp_path / "killed" / f"{scenario.stem}-sweep"
    killed = workers[0]
    running = subprocess.Popen(sweep_command(scenario, address, design_fmus, tmp_path / "killed"), cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while not (folder / "sweep.json").exists() and running.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        size = json.loads((folder / "sweep.json").read_text())["batch_size"]
        batches = -(-SAMPLES // size)
        while (len(list(folder.glob("parts/batch-*.parquet"))) < batches // 2 and running.poll() is None
               and time.monotonic() < deadline):
            time.sleep(0.01)
        os.kill(killed.pid, signal.SIGKILL)
        at_kill = len(list(folder.glob("parts/batch-*.parquet")))
        still_running = running.poll() is None
        out, err = running.communicate(timeout=300)
    finally:
        if running.poll() is None:
            running.kill()
            running.wait()
    assert killed.wait(timeout=10) == -signal.SIGKILL
    assert still_running and batches // 2 <= at_kill < batches, "the worker must die with batches still to run"
    assert running.returncode == 0, err[-2000:]
    said = " ".join(out.split())
    assert f"{SAMPLES} samples x 2 cases = {2 * SAMPLES} runs ({batches} batches run now)" in said
    assert "0 runs failed" in said
    with Client(address, timeout=30) as client:  # nothing restarted the killed worker: the survivor finished
        assert list(client.run(os.getpid).values()) == [workers[1].pid]
    assert len(list(folder.glob("parts/batch-*.parquet"))) == batches
    assert_every_run_once(folder / "samples.parquet", SAMPLES, 2)
    expected = pq.read_table(tmp_path / "reference" / f"{scenario.stem}-sweep" / "samples.parquet")
    assert same_table(pq.read_table(folder / "samples.parquet"), expected)
    assert (folder / "samples.csv").read_bytes() == \
        (tmp_path / "reference" / f"{scenario.stem}-sweep" / "samples.csv").read_bytes()
