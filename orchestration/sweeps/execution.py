"""Run batches of sweep samples in this process or on dask.distributed workers.

The FMUs travel with the work, as bytes in a :class:`SweepJob` scattered once
to every worker, so workers need tcpa-fmi installed but no shared filesystem.
On a worker, a :class:`MasterCachePlugin` holds a :class:`MasterCache`: each
FMU is written to a local folder and loaded once per worker thread, and that
thread's :class:`~tcpa_fmi.orchestration.sweeps.runner.SampleRunner` co-simulates every sample of every
batch the thread receives (``fmi2Reset`` between runs, no instantiation) and computes its metrics there.  A batch comes
back as a :class:`BatchResult` (a float array of metrics and the errors), from
which the client makes the rows (:func:`batch_rows`).  A sample whose run
raises :class:`~tcpa_fmi.orchestration.errors.SimulationError` (an invalid sampled
value the FMU rejects) is recorded as failed with the FMU's message, and
``fmi2Reset`` brings the FMUs out of their error state for the next run; only
an FMU that refuses the reset is loaded again.
"""

from __future__ import annotations

import hashlib
import io
import itertools
import logging
import os
import shutil
import signal
import tempfile
import threading
import time
import uuid
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np
from fmpy import read_model_description
from distributed import WorkerPlugin

from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.fmu_interface import once_per_process
from tcpa_fmi.orchestration.fmu_files import fmu_file
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import Case, Scenario, is_fmu_file
from tcpa_fmi.orchestration.sweeps.runner import SampleRunner
from tcpa_fmi.orchestration.sweeps.sampling import Sample, SweepOptionError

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
    def single_instance(self) -> bool:
        """Whether an FMU of the job may be instantiated only once per process: the threads of a worker
        then share one runner, one batch at a time (:meth:`MasterCache.exclusive`)."""
        return any(once_per_process(read_model_description(io.BytesIO(data))) for data in self.fmus.values())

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
    """The bytes of every FMU the scenario names: an own FMU's from ``fmu_dir``, an FMU file's from its path
    (keyed by that path), shipped to the workers, which need not see the client's files."""
    return {c.fmu: fmu_file(c, fmu_dir).read_bytes() for c in scenario.components.values()}


def _local_copy(folder: Path, name: str) -> Path:
    """Where a worker writes FMU ``name`` of a job in its ``folder``: ``<name>.fmu`` for an own FMU; for an FMU
    file, its own file name in a subfolder named by a hash of its client path (two files of one name stay
    apart, and nothing of the client's path becomes a path on the worker)."""
    if not is_fmu_file(name):
        return folder / f"{name}.fmu"
    return folder / "files" / hashlib.sha256(name.encode()).hexdigest()[:16] / Path(name).name


def local_scenario(scenario: Scenario, folder: Path) -> Scenario:
    """``scenario`` with each FMU-file component pointed at the worker's copy in ``folder``."""
    if not any(c.file is not None for c in scenario.components.values()):
        return scenario
    components = {name: replace(c, fmu=str(_local_copy(folder, c.fmu))) if c.file is not None else c
                  for name, c in scenario.components.items()}
    return replace(scenario, components=components)


@dataclass(frozen=True)
class SampleRun:
    """One sample to run: its draws and, per case name, the parameter values they give."""

    sample: Sample
    values: dict[str, dict[str, float]]


@dataclass(frozen=True, eq=False)
class Batch:
    """Batch ``index``: consecutive samples, the unit of work and of the files under ``parts/``.

    Held as a few arrays, not as an object per sample: a batch's task message is small to pickle, and what
    dask keeps of the messages it sent (its logs of recent messages, up to
    ``distributed.admin.low-level-log-length`` of them, in the scheduler and the client) stays small
    however many samples a batch holds.

    Attributes
    ----------
    index : int
    samples : numpy.ndarray
        int64, (n,): the samples' indices.
    seeds : numpy.ndarray
        uint64, (n,): each sample's own seed (:func:`~tcpa_fmi.orchestration.sweeps.sampling.sample_seed`).
    draws : numpy.ndarray
        float64, (n, targets): each sample's draws, in ``--vary`` order.
    values : numpy.ndarray
        float64, (n, cases, targets): the value of each varied parameter in each case of each sample.
    targets : tuple of str
        The varied parameters (``component.parameter``), in ``--vary`` order.
    cases : tuple of str
        The names of the cases each sample runs, in order.
    """

    index: int
    samples: np.ndarray
    seeds: np.ndarray
    draws: np.ndarray
    values: np.ndarray
    targets: tuple[str, ...]
    cases: tuple[str, ...]

    @classmethod
    def of(cls, index: int, runs: Sequence[SampleRun], cases: Sequence[Case], targets: Sequence[str]) -> "Batch":
        """Batch ``index`` of ``runs``, each with a value of every target in every case."""
        n = len(runs)
        return cls(index, np.array([r.sample.index for r in runs], dtype=np.int64).reshape(n),
                   np.array([r.sample.seed for r in runs], dtype=np.uint64).reshape(n),
                   np.array([r.sample.draws for r in runs], dtype=np.float64).reshape(n, len(targets)),
                   np.array([[[r.values[c.name][t] for t in targets] for c in cases] for r in runs],
                            dtype=np.float64).reshape(n, len(cases), len(targets)),
                   tuple(targets), tuple(c.name for c in cases))

    def __len__(self) -> int:
        return len(self.samples)

    def head(self, n: int) -> "Batch":
        """The batch of this one's first ``n`` samples (same index)."""
        return Batch(self.index, self.samples[:n], self.seeds[:n], self.draws[:n], self.values[:n], self.targets,
                     self.cases)

    def case_values(self, run: int, case: int) -> dict[str, float]:
        """``target -> value`` of case number ``case`` of run ``run``."""
        return dict(zip(self.targets, self.values[run, case].tolist()))

    @property
    def runs(self) -> tuple[SampleRun, ...]:
        """The batch as one :class:`SampleRun` per sample."""
        return tuple(SampleRun(Sample(i, seed, tuple(draws)),
                               {name: self.case_values(r, c) for c, name in enumerate(self.cases)})
                     for r, (i, seed, draws) in enumerate(zip(self.samples.tolist(), self.seeds.tolist(),
                                                              self.draws.tolist())))


def result_row(sample: Sample, case: Case, values: dict[str, float], metrics: dict[str, float],
               error: str = "") -> dict[str, Any]:
    """One row of ``samples.csv``: sample, seed, case, its labels, sampled values, metrics, error."""
    return {"sample": sample.index, "seed": sample.seed, "case": case.name, "labels": dict(case.labels),
            "values": dict(values), "metrics": dict(metrics), "error": error}


class MasterCache:
    """Sample runners, and Masters, by (job key, thread): each FMU written to a local folder and instantiated
    once."""

    def __init__(self) -> None:
        self._runners: dict[tuple[str, int], SampleRunner] = {}
        self._masters: dict[tuple[str, int], Master] = {}
        self._folders: dict[str, Path] = {}
        self._exclusive: dict[str, threading.Lock] = {}
        self._lock = threading.Lock()

    def _key(self, job: SweepJob) -> tuple[str, int]:
        """(job, thread): one runner per thread, or per process for a job of :attr:`SweepJob.single_instance`."""
        return job.key, 0 if job.single_instance else threading.get_ident()

    def exclusive(self, job: SweepJob) -> Any:
        """A context in which the calling thread runs ``job``'s batch: the job's lock where its runner is shared by
        the threads (:attr:`SweepJob.single_instance`), else nothing to wait for."""
        if not job.single_instance:
            return nullcontext()
        with self._lock:
            return self._exclusive.setdefault(job.key, threading.Lock())

    def master(self, job: SweepJob) -> Master:
        """The calling thread's Master of ``job``'s whole scenario (its ``record`` kept, which a sweep's
        runner leaves out), created on first use: for a caller reading more than the metrics' signals, such as
        the controller design's figures of merit (u and u_c)."""
        key = self._key(job)
        if key not in self._masters:
            folder = self._folder(job)
            self._masters[key] = Master(local_scenario(job.scenario, folder), folder)
        return self._masters[key]

    def runner(self, job: SweepJob) -> SampleRunner:
        """The calling thread's runner for ``job``, created on first use."""
        key = self._key(job)
        if key not in self._runners:
            folder = self._folder(job)
            self._runners[key] = SampleRunner(local_scenario(job.scenario, folder), folder)
        return self._runners[key]

    def recover(self, job: SweepJob) -> None:
        """After a failed run: reset the calling thread's runner for ``job`` out of the error state, or, if an
        FMU refuses the reset, close it (the next run loads a fresh one)."""
        runner = self._runners.get(self._key(job))
        if runner is None:
            return
        try:
            runner.recover()
        except SimulationError as exc:
            logger.info("%s; loading the FMUs again", exc)
            self.discard(job)

    def discard(self, job: SweepJob) -> None:
        """Close the calling thread's runner for ``job``."""
        runner = self._runners.pop(self._key(job), None)
        if runner is not None:
            runner.close()

    def _folder(self, job: SweepJob) -> Path:
        with self._lock:
            if job.key not in self._folders:
                folder = Path(tempfile.mkdtemp(prefix="tcpa-fmi-sweep-"))
                for name, data in job.fmus.items():
                    target = _local_copy(folder, name)
                    target.parent.mkdir(parents=True, exist_ok=True)
                    target.write_bytes(data)
                self._folders[job.key] = folder
            return self._folders[job.key]

    def close(self) -> None:
        """Close every runner and Master and remove the FMU folders."""
        for runner in self._runners.values():
            runner.close()
        self._runners.clear()
        for master in self._masters.values():
            master.close()
        self._masters.clear()
        for folder in self._folders.values():
            shutil.rmtree(folder, ignore_errors=True)
        self._folders.clear()


@dataclass(frozen=True)
class BatchResult:
    """What a worker sends back for a batch: per run (sample by sample, case by case) its metrics, and the
    errors of the runs that failed."""

    index: int
    metrics: np.ndarray
    """float64, one row per run, one column per metric of the scenario (NaN for a failed run)."""
    errors: dict[int, str]
    """Run number -> the failure's message."""


def batch_rows(job: SweepJob, batch: Batch, result: BatchResult) -> list[dict[str, Any]]:
    """The rows of a batch's result (:func:`result_row`; a failed run has no metrics)."""
    names = [spec.name for spec in job.scenario.metrics]
    rows = []
    for n, (run, case) in enumerate((run, case) for run in batch.runs for case in job.cases):
        values = run.values[case.name]
        if n in result.errors:
            rows.append(result_row(run.sample, case, values, {}, result.errors[n]))
        else:
            rows.append(result_row(run.sample, case, values,
                                   dict(zip(names, result.metrics[n].tolist()))))
    return rows


def run_batch_with(cache: MasterCache, job: SweepJob, batch: Batch) -> BatchResult:
    """Co-simulate every case of every sample of ``batch``; return its metrics and errors.

    A failed run resets the FMUs out of their error state for the next one (:meth:`MasterCache.recover`).
    """
    metrics = np.full((len(batch) * len(job.cases), len(job.scenario.metrics)), np.nan)
    errors = {}
    n = 0
    with cache.exclusive(job):
        for r in range(len(batch)):
            for c, case in enumerate(job.cases):
                try:
                    metrics[n] = cache.runner(job).run(case, batch.case_values(r, c))
                except SimulationError as exc:
                    logger.info("sample %d, case %s failed: %s", batch.samples[r], case.name, exc)
                    cache.recover(job)
                    errors[n] = str(exc)
                n += 1
    return BatchResult(batch.index, metrics, errors)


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
            logging.getLogger("tcpa_fmi.orchestration").setLevel(self.log_level)
        self.cache = MasterCache()

    def teardown(self, worker) -> None:
        if self.cache is not None:
            self.cache.close()


class PauseProfiler(WorkerPlugin):
    """Pause a worker's statistical profiler while the plugin is registered (restarted on teardown).

    Every 10 ms the profiler walks the stack of the thread running a task, on the worker's event loop and
    holding the GIL: for a sweep's batches (time spent in the C loop, the rest in a few short calls) that is
    about a tenth of the worker process's CPU time besides the tasks, which on a machine with as many cores as
    workers is taken from the tasks.  A worker started with ``distributed.worker.profile.enabled: false``
    has no profiler to pause.
    """

    CALLBACKS = ("profile", "profile-cycle")
    """The worker's periodic callbacks of the profiler (``Worker.periodic_callbacks``)."""

    def __init__(self) -> None:
        self.paused: list[str] = []

    def setup(self, worker) -> None:
        self.paused = []
        for name in self.CALLBACKS:
            callback = worker.periodic_callbacks.get(name)
            if callback is not None and callback.is_running():
                callback.stop()
                self.paused.append(name)

    def teardown(self, worker) -> None:
        for name in self.paused:
            worker.periodic_callbacks[name].start()
        self.paused = []


class IgnoreInterrupt(WorkerPlugin):
    """Workers of a LocalCluster ignore Ctrl-C: it reaches the whole process group, and the client closes them."""

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_batch(job: SweepJob, batch: Batch, plugin: str) -> BatchResult:
    """Task function on a dask worker: run ``batch`` with the worker's cached Masters."""
    from distributed import get_worker

    try:
        cache = get_worker().plugins[plugin].cache
    except KeyError:
        raise RuntimeError(f"worker plugin {plugin!r} is not registered on this worker") from None
    return run_batch_with(cache, job, batch)


OnBatch = Callable[[Batch, BatchResult], None]
"""Called with (batch, its result) as each batch completes, in the client."""


def run_serial(job: SweepJob, batches: Sequence[Batch], on_batch: OnBatch) -> None:
    """Run ``batches`` one after the other in this process (the reference for the distributed runs)."""
    cache = MasterCache()
    try:
        for batch in batches:
            on_batch(batch, run_batch_with(cache, job, batch))
    finally:
        cache.close()


WARM_UP_SAMPLES = 8
"""Samples of the first batch each worker runs when it loads a job (their results discarded)."""


def load_on_worker(job: SweepJob, plugin: str, warm_up: Batch | None = None) -> None:
    """Task function: load ``job``'s FMUs into the worker's cache (what its first batch would do) and run the
    samples of ``warm_up``, discarding their results: what a runner does once (each case's plan template, the
    presets read, the buffers, the interpreter's first passes over the code of a run) is then start-up, not
    part of the first batch."""
    from distributed import get_worker

    try:
        cache = get_worker().plugins[plugin].cache
    except KeyError:
        raise RuntimeError(f"worker plugin {plugin!r} is not registered on this worker") from None
    with cache.exclusive(job):
        cache.runner(job)
    if warm_up is not None:
        run_batch_with(cache, job, warm_up)


@dataclass(frozen=True)
class DistributedTimes:
    """Where the wall time of :func:`run_distributed` went [s]."""

    start_up: float
    """Registering the plugin, shipping the job (FMUs) and loading it on every worker."""
    simulate: float
    """From submitting the batches to the last one handled."""


IN_FLIGHT_PER_WORKER = 3
"""Batches submitted ahead per worker: enough to keep a worker busy while the client handles a result, few
enough that the client holds a handful of batches whatever the sweep's size (they are planned as submitted)."""


def run_distributed(client, job: SweepJob, batches: Sequence[Batch], on_batch: OnBatch,
                    worker_log_level: int | None = None) -> DistributedTimes:
    """Run ``batches`` as tasks on the workers of a ``distributed.Client``, handling each as it completes.

    The workers' profiler is paused meanwhile (:class:`PauseProfiler`).  The job is scattered to every worker
    and loaded there first (one task per worker, on the thread its
    batches run on: workers of one thread, as :func:`dask_client` makes them); a worker that joins later,
    or a batch that lands on another thread, loads it on first use.  ``worker_log_level`` is passed to
    :class:`MasterCachePlugin`.  At most :data:`IN_FLIGHT_PER_WORKER` batches per worker (at least 4) are
    submitted at a time, the next one as one completes: ``batches`` may plan each batch when it is read, and
    the client's memory does not grow with the sweep.
    """
    from distributed import as_completed, wait

    began = time.perf_counter()
    if not len(batches):
        return DistributedTimes(0.0, 0.0)
    plugin = f"tcpa-fmi-sweep-{uuid.uuid4().hex[:8]}"
    client.register_plugin(MasterCachePlugin(worker_log_level), name=plugin)
    running: dict[Any, Batch] = {}
    try:
        client.register_plugin(PauseProfiler(), name=f"{plugin}-pause-profiler")
        shared = client.scatter(job, broadcast=True, hash=False)
        workers = list(client.scheduler_info()["workers"])
        queue = iter(batches)
        first = next(queue)
        queue = itertools.chain([first], queue)
        warm_up = first.head(WARM_UP_SAMPLES)
        loads = [client.submit(load_on_worker, shared, plugin, warm_up, key=f"{plugin}-load-{i}", workers=[address],
                               allow_other_workers=True, pure=False)  # a worker lost meanwhile: another loads it
                 for i, address in enumerate(workers)]
        wait(loads)
        for load in loads:
            if load.status == "error":
                load.result()  # raises the worker's exception (a job it cannot load)
        loaded = time.perf_counter()
        ahead = max(4, IN_FLIGHT_PER_WORKER * len(workers))

        def submit_next() -> Any:
            batch = next(queue, None)
            if batch is None:
                return None
            future = client.submit(run_batch, shared, batch, plugin, key=f"{plugin}-batch-{batch.index}",
                                   pure=False)
            running[future] = batch
            return future

        completed = as_completed([f for f in (submit_next() for _ in range(ahead)) if f is not None])
        for future in completed:
            result = future.result()
            on_batch(running.pop(future), result)
            following = submit_next()
            if following is not None:
                completed.add(following)
        times = DistributedTimes(loaded - began, time.perf_counter() - loaded)
        logger.info("start-up %.2f s (job shipped and loaded on %d workers), batches %.2f s", times.start_up,
                    len(loads), times.simulate)
        return times
    finally:  # best effort: after Ctrl-C or a lost cluster the scheduler may be gone already
        try:
            client.cancel(list(running))
            client.unregister_worker_plugin(plugin)
            client.unregister_worker_plugin(f"{plugin}-pause-profiler")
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
