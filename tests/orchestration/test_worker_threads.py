"""A pool's worker processes share the cores out: each one's BLAS runs on its share, not on every core."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from tcpa_fmi.orchestration.api import run_and_identify as run_with_identification
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.scenario_pool import run_pooled
from tcpa_fmi.orchestration.worker_threads import THREAD_VARIABLES, share_cores, threads_per_worker
from tests.orchestration.test_cli import SMALL


def _blas_threads() -> list[int]:
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info

    return sorted({info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas"})


def _no_thread_variables(monkeypatch):
    for name in THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)


def _run_recording_blas_threads(scenario, fmu_dir, out, *args):
    (Path(out) / f"{scenario.id}.blas").write_text(" ".join(map(str, _blas_threads())))
    return run_with_identification(scenario, fmu_dir, out, *args)


def test_threads_per_worker_divides_the_cores_and_gives_each_worker_at_least_one():
    assert threads_per_worker(2, cores=8) == 4
    assert threads_per_worker(3, cores=8) == 2
    assert threads_per_worker(4, cores=2) == 1
    assert threads_per_worker(0, cores=2) == 2


def test_a_spawned_worker_limits_numpys_and_scipys_blas_imported_after_it(monkeypatch):
    _no_thread_variables(monkeypatch)
    cores = os.cpu_count() or 1
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=share_cores,
                             initargs=(cores,)) as pool:
        assert pool.submit(_blas_threads).result() == [1]


def test_a_users_thread_variable_wins(monkeypatch):
    _no_thread_variables(monkeypatch)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=share_cores,
                             initargs=(64,)) as pool:  # share_cores alone would give 1 thread
        assert pool.submit(_blas_threads).result() == [min(2, os.cpu_count() or 1)]  # OpenBLAS: at most the cores


def test_reproduces_pool_workers_run_blas_on_their_share_of_the_cores(native_fmu_dir, tmp_path, monkeypatch):
    _no_thread_variables(monkeypatch)
    (tmp_path / "small.toml").write_text(SMALL)
    scenario = load_scenario(tmp_path / "small.toml")
    jobs = os.cpu_count() or 1
    run_pooled([scenario], native_fmu_dir, tmp_path, "native", jobs, _run_recording_blas_threads)
    assert (tmp_path / f"{scenario.id}.blas").read_text() == str(threads_per_worker(jobs))
