"""Run batches of sweep samples in this process or on dask.distributed workers.

The FMUs travel with the work, as bytes in a :class:`SweepJob` scattered once
to every worker, so workers need tcpa-fmi installed but no shared filesystem.
On a worker, a :class:`MasterCachePlugin` holds a :class:`MasterCache`: each
FMU is written to a local folder and loaded once per worker thread, and that
:class:`~orchestration.master.Master` co-simulates every sample of every batch
the thread receives (``fmi2Reset`` between runs), and the metrics are computed
there on the run's arrays.  A sample whose run raises
:class:`~orchestration.errors.SimulationError` (an invalid sampled value the
FMU rejects) is recorded as failed with the FMU's message, and ``fmi2Reset``
brings the FMUs out of their error state for the next run; only an FMU that
refuses the reset is loaded again.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import signal
import tempfile
import threading
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
from distributed import WorkerPlugin

from orchestration.errors import SimulationError
from orchestration.master import Master
from orchestration.scenario import Case, Scenario
from orchestration.sweeps.sampling import Sample, SweepOptionError
from tcpa_fmi.metrics import METRICS

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepJob:
    """Everything a worker needs besides its batch: the scenario, its cases and the FMUs as bytes.

    Attributes
    ----------
    scenario : Scenario
    cases : tuple of Case
        The cases each sample runs, in order.
    fmus : dict
        FMU name -> contents of ``<name>.fmu``.
    """

    scenario: Scenario
    cases: tuple[Case, ...]
    fmus: dict[str, bytes] = field(repr=False)

    @cached_property
    def key(self) -> str:
        """Hash of the FMUs and the scenario: workers cache one Master per key (and thread)."""
        digest = hashlib.sha256(repr(self.scenario).encode())
        for name in sorted(self.fmus):
            digest.update(name.encode() + b"\0" + hashlib.sha256(self.fmus[name]).digest())
        return digest.hexdigest()


def fmu_hashes(fmus: dict[str, bytes]) -> dict[str, str]:
    """FMU name -> SHA-256 of its file (recorded in ``sweep.json``, checked by ``--resume``)."""
    return {name: hashlib.sha256(data).hexdigest() for name, data in sorted(fmus.items())}


def read_fmus(scenario: Scenario, fmu_dir: Path) -> dict[str, bytes]:
    """The bytes of every FMU the scenario names, read from ``fmu_dir``."""
    return {c.fmu: (Path(fmu_dir) / f"{c.fmu}.fmu").read_bytes() for c in scenario.components.values()}


@dataclass(frozen=True)
class SampleRun:
    """One sample to run: its draws and, per case name, the parameter values they give."""

    sample: Sample
    values: dict[str, dict[str, float]]


@dataclass(frozen=True)
class Batch:
    """Batch ``index``: consecutive samples, the unit of work and of the files under ``parts/``."""

    index: int
    runs: tuple[SampleRun, ...]


def result_row(sample: Sample, case: Case, values: dict[str, float], metrics: dict[str, float],
               error: str = "") -> dict[str, Any]:
    """One row of ``samples.csv``: sample, seed, case, its labels, sampled values, metrics, error."""
    return {"sample": sample.index, "seed": sample.seed, "case": case.name, "labels": dict(case.labels),
            "values": dict(values), "metrics": dict(metrics), "error": error}


class MasterCache:
    """Masters by (job key, thread): each FMU written to a local folder and instantiated once."""

    def __init__(self) -> None:
        self._masters: dict[tuple[str, int], Master] = {}
        self._folders: dict[str, Path] = {}
        self._lock = threading.Lock()

    def master(self, job: SweepJob) -> Master:
        """The calling thread's Master for ``job``, created on first use."""
        key = (job.key, threading.get_ident())
        if key not in self._masters:
            self._masters[key] = Master(job.scenario, self._folder(job))
        return self._masters[key]

    def recover(self, job: SweepJob) -> None:
        """After a failed run: reset the calling thread's Master for ``job`` out of the error state, or, if an
        FMU refuses the reset, close it (the next run loads a fresh one)."""
        key = (job.key, threading.get_ident())
        master = self._masters.get(key)
        if master is None:
            return
        try:
            master.reset()
        except SimulationError as exc:
            logger.info("%s; loading the FMUs again", exc)
            self.discard(job)

    def discard(self, job: SweepJob) -> None:
        """Close the calling thread's Master for ``job``."""
        master = self._masters.pop((job.key, threading.get_ident()), None)
        if master is not None:
            master.close()

    def _folder(self, job: SweepJob) -> Path:
        with self._lock:
            if job.key not in self._folders:
                folder = Path(tempfile.mkdtemp(prefix="tcpa-fmi-sweep-"))
                for name, data in job.fmus.items():
                    (folder / f"{name}.fmu").write_bytes(data)
                self._folders[job.key] = folder
            return self._folders[job.key]

    def close(self) -> None:
        """Close every Master and remove the FMU folders."""
        for master in self._masters.values():
            master.close()
        self._masters.clear()
        for folder in self._folders.values():
            shutil.rmtree(folder, ignore_errors=True)
        self._folders.clear()


def window_metrics(scenario: Scenario, time: np.ndarray, columns: dict[str, np.ndarray]) -> dict[str, float]:
    """Every metric of the scenario on one run's arrays: the values of
    :func:`~orchestration.results.case_metrics`, with each window cut as a slice of the sorted time [s]
    (the same samples as its mask, without copying them)."""
    half = scenario.step_size / 2
    values = {}
    signals = {m.output for m in scenario.metrics} | {m.reference for m in scenario.metrics}
    columns = {name: np.ascontiguousarray(columns[name]) for name in signals}  # a copy each: faster to scan
    for spec in scenario.metrics:
        start, stop = spec.window
        window = slice(int(np.searchsorted(time, start - half, "left")), int(np.searchsorted(time, stop + half, "right")))
        value = METRICS[spec.kind](time[window], columns[spec.output][window], columns[spec.reference][window])
        values[spec.name] = float(value)
    return values


def run_batch_with(cache: MasterCache, job: SweepJob, batch: Batch) -> tuple[int, list[dict[str, Any]]]:
    """Co-simulate every case of every sample of ``batch``; return (batch index, rows).

    A failed run resets the FMUs out of their error state for the next one (:meth:`MasterCache.recover`).
    """
    rows = []
    for run in batch.runs:
        for case in job.cases:
            values = run.values[case.name]
            master = cache.master(job)
            try:
                time, columns = master.run_arrays(Case(case.name, case.labels, {**case.settings, **values}))
            except SimulationError as exc:
                logger.info("sample %d, case %s failed: %s", run.sample.index, case.name, exc)
                cache.recover(job)
                rows.append(result_row(run.sample, case, values, {}, str(exc)))
                continue
            rows.append(result_row(run.sample, case, values, window_metrics(job.scenario, time, columns)))
    return batch.index, rows


class MasterCachePlugin(WorkerPlugin):
    """A dask worker plugin holding the worker's :class:`MasterCache` (closed on teardown).

    Parameters
    ----------
    log_level : int, optional
        Level set on the worker's ``orchestration`` loggers (the FMU messages of
        failed samples, which the rows already carry); None leaves the worker's
        logging as it is.
    """

    def __init__(self, log_level: int | None = None) -> None:
        self.log_level = log_level
        self.cache: MasterCache | None = None

    def setup(self, worker) -> None:
        if self.log_level is not None:
            logging.getLogger("orchestration").setLevel(self.log_level)
        self.cache = MasterCache()

    def teardown(self, worker) -> None:
        if self.cache is not None:
            self.cache.close()


class IgnoreInterrupt(WorkerPlugin):
    """Workers of a LocalCluster ignore Ctrl-C: it reaches the whole process group, and the client closes them."""

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_batch(job: SweepJob, batch: Batch, plugin: str) -> tuple[int, list[dict[str, Any]]]:
    """Task function on a dask worker: run ``batch`` with the worker's cached Masters."""
    from distributed import get_worker

    try:
        cache = get_worker().plugins[plugin].cache
    except KeyError:
        raise RuntimeError(f"worker plugin {plugin!r} is not registered on this worker") from None
    return run_batch_with(cache, job, batch)


OnBatch = Callable[[int, list[dict[str, Any]]], None]
"""Called with (batch index, rows) as each batch completes."""


def run_serial(job: SweepJob, batches: list[Batch], on_batch: OnBatch) -> None:
    """Run ``batches`` one after the other in this process (the reference for the distributed runs)."""
    cache = MasterCache()
    try:
        for batch in batches:
            on_batch(*run_batch_with(cache, job, batch))
    finally:
        cache.close()


def load_on_worker(job: SweepJob, plugin: str) -> None:
    """Task function: load ``job``'s FMUs into the worker's cache (what its first batch would do)."""
    from distributed import get_worker

    try:
        cache = get_worker().plugins[plugin].cache
    except KeyError:
        raise RuntimeError(f"worker plugin {plugin!r} is not registered on this worker") from None
    cache.master(job)


@dataclass(frozen=True)
class DistributedTimes:
    """Where the wall time of :func:`run_distributed` went [s]."""

    start_up: float
    """Registering the plugin, shipping the job (FMUs) and loading it on every worker."""
    simulate: float
    """From submitting the batches to the last one handled."""


def run_distributed(client, job: SweepJob, batches: list[Batch], on_batch: OnBatch,
                    worker_log_level: int | None = None) -> DistributedTimes:
    """Run ``batches`` as tasks on the workers of a ``distributed.Client``, handling each as it completes.

    The job is scattered to every worker and loaded there first (one task per worker, on the thread its
    batches run on: workers of one thread, as :func:`dask_client` makes them); a worker that joins later,
    or a batch that lands on another thread, loads it on first use.  ``worker_log_level`` is passed to
    :class:`MasterCachePlugin`.
    """
    from distributed import as_completed, wait

    began = time.perf_counter()
    if not batches:
        return DistributedTimes(0.0, 0.0)
    plugin = f"tcpa-fmi-sweep-{uuid.uuid4().hex[:8]}"
    client.register_plugin(MasterCachePlugin(worker_log_level), name=plugin)
    futures = []
    try:
        shared = client.scatter(job, broadcast=True, hash=False)
        loads = [client.submit(load_on_worker, shared, plugin, key=f"{plugin}-load-{i}", workers=[address],
                               allow_other_workers=True, pure=False)  # a worker lost meanwhile: another loads it
                 for i, address in enumerate(client.scheduler_info()["workers"])]
        wait(loads)
        for load in loads:
            if load.status == "error":
                load.result()  # raises the worker's exception (a job it cannot load)
        loaded = time.perf_counter()
        futures = [client.submit(run_batch, shared, batch, plugin, key=f"{plugin}-batch-{batch.index}", pure=False)
                   for batch in batches]
        for future in as_completed(futures):
            on_batch(*future.result())
        times = DistributedTimes(loaded - began, time.perf_counter() - loaded)
        logger.info("start-up %.2f s (job shipped and loaded on %d workers), batches %.2f s", times.start_up,
                    len(loads), times.simulate)
        return times
    finally:  # best effort: after Ctrl-C or a lost cluster the scheduler may be gone already
        try:
            client.cancel(futures)
            client.unregister_worker_plugin(plugin)
        except Exception as exc:
            logger.debug("cleaning up the tasks and plugin %s failed: %s", plugin, exc)


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client`` of an existing cluster (``scheduler`` address) or of a LocalCluster.

    Parameters
    ----------
    scheduler : str, optional
        ``tcp://host:port`` of a running ``dask scheduler``.
    workers : int, optional
        Worker processes of the LocalCluster (one thread each; default: the cores).
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler)
        except (OSError, ValueError, TypeError) as exc:  # unreachable, or not a scheduler address
            raise SweepOptionError("--scheduler", scheduler, f"cannot connect: {exc}") from exc
        with client:
            yield client
        return
    # no dashboard; the scheduler's HTTP endpoints on a free local port (not 8787, which another cluster may hold)
    with LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
                      dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.register_plugin(IgnoreInterrupt(), name="tcpa-fmi-ignore-interrupt")
        yield client
