"""Monte Carlo robustness sweep of a scenario: plan the samples, run the batches, write the results.

:func:`run_sweep` checks the sweep against the scenario and its FMUs, draws
every sample (:mod:`tcpa_fmi.orchestration.sweeps.sampling`), cuts them into batches,
hands the batches not yet on disk to an executor (by default a dask
LocalCluster, :func:`on_dask`; :func:`~tcpa_fmi.orchestration.sweeps.execution.run_serial`
runs them in this process), stores each batch as it completes as a Parquet
part (:mod:`tcpa_fmi.orchestration.sweeps.store`) and finally compacts the parts
into ``samples.parquet`` and writes ``samples.csv`` (up to :data:`CSV_MAX_RUNS`
runs, or as asked), ``summary.json``, the figures and ``summary.md`` into
``<out_dir>/<scenario>-sweep/``.  The batches are planned (their samples drawn)
as the executor reads them, and the client keeps no row of the sweep in memory:
its memory does not grow with the number of samples.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import logging
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fmpy import read_model_description

from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.fmu_files import fmu_file, interfaces_of
from tcpa_fmi.orchestration.names import check_name, inside
from tcpa_fmi.orchestration.results import atomic_path, write_json
from tcpa_fmi.orchestration.scenario import Case, Scenario
from tcpa_fmi.orchestration.sweeps.execution import (Batch, BatchResult, OnBatch, SweepJob,
                                                     dask_client, fmu_hashes, read_fmus, run_distributed)
from tcpa_fmi.orchestration.sweeps.runner import SampleRunner
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError, Vary, draw_samples
from tcpa_fmi.orchestration.sweeps.store import SAMPLES, Layout, SweepStore, read_parquet, table_rows
from tcpa_fmi.orchestration.sweeps.summary import summarize_parts, summary_markdown, write_samples_csv_from_parquet

logger = logging.getLogger(__name__)

Executor = Callable[[SweepJob, Sequence[Batch], OnBatch], None]
"""Runs batches and calls ``on_batch(batch, result)`` as each completes."""

CSV_MAX_RUNS = 10_000
"""Runs (samples x cases) up to which a sweep writes ``samples.csv`` beside ``samples.parquet`` unless told."""


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs.

    Attributes
    ----------
    scenario : Scenario
    varies : tuple of Vary
        The varied parameters (:func:`~tcpa_fmi.orchestration.sweeps.sampling.parse_varies`).
    samples : int
        Number of samples; each runs every selected case.
    seed : int
        Seed of the sweep; sample ``i`` depends on (seed, i) only.
    cases : tuple of str
        Names of the cases to run (empty: every case of the scenario).
    """

    scenario: Scenario
    varies: tuple[Vary, ...]
    samples: int
    seed: int = 0
    cases: tuple[str, ...] = ()


@dataclass(frozen=True)
class SweepResult:
    """What a sweep wrote: its folder, ``summary.json`` and the figures; its rows on demand."""

    out_dir: Path
    summary: dict[str, Any]
    figures: list[Path]
    ran_batches: int
    """Batches run by this call (fewer than all when resuming)."""
    layout: Layout
    csv: bool
    """Whether ``samples.csv`` was written."""

    @property
    def samples(self) -> Path:
        """``samples.parquet``: every run, in sample and case order."""
        return self.out_dir / SAMPLES

    @cached_property
    def rows(self) -> list[dict[str, Any]]:
        """Every row of ``samples.parquet`` as a dict (sample, seed, case, labels, values, metrics, error), read
        when first asked for: a large sweep is better read column by column
        (``pyarrow.parquet.ParquetFile(path).read(columns=[...])``)."""
        return list(table_rows(read_parquet(self.samples), self.layout))


BATCH_SECONDS = 0.5
"""Run time [s] (CPU time) a batch aims at: long against a task's cost in the worker, scheduler and client (a few ms),
short against the sweep (the last batch keeps one worker busy while the others idle; the work a lost worker
takes with it)."""
MIN_BATCHES = 16
"""Batches a sweep is cut into at least (when its batches still hold :data:`MIN_BATCH_SECONDS` of runs), so
that every worker stays busy."""
MIN_BATCH_SECONDS = 0.05
"""Run time [s] (CPU time) a batch holds at least, unless the whole sweep is shorter: a batch costs its worker
0.5-1 ms of thread CPU besides its runs (its task handled between two batches takes the core's caches), which
a short sweep's small batches would pay per run (measured: 10^3 runs of 2,000 steps on 2 workers, 63-sample
batches 5-9 % dearer a run than 125-sample ones)."""


def batch_size(samples: int, sample_seconds: float) -> int:
    """Samples per batch: as many as run in :data:`BATCH_SECONDS`, at most ``samples / MIN_BATCHES``, but as
    many as run in :data:`MIN_BATCH_SECONDS` at least (and at least 1, at most ``samples``).

    Parameters
    ----------
    samples : int
    sample_seconds : float
        Measured run time of one sample (every case) [s].
    """
    if sample_seconds <= 0:
        return max(1, math.ceil(samples / MIN_BATCHES))
    by_time = math.floor(BATCH_SECONDS / sample_seconds)
    at_least = math.ceil(MIN_BATCH_SECONDS / sample_seconds)
    return max(1, min(samples, max(at_least, min(by_time, math.ceil(samples / MIN_BATCHES)))))


def on_dask(scheduler: str | None = None, workers: int | None = None,
            worker_log_level: int | None = None) -> Executor:
    """An executor on dask.distributed: the cluster at ``scheduler``, else a LocalCluster of ``workers`` processes.

    ``worker_log_level`` sets the level of the workers' ``orchestration`` loggers
    (e.g. ``logging.CRITICAL`` to keep a LocalCluster's FMU messages off the terminal).
    """
    def execute(job: SweepJob, batches: list[Batch], on_batch: OnBatch) -> None:
        if not batches:
            return
        with dask_client(scheduler, workers) as client:
            run_distributed(client, job, batches, on_batch, worker_log_level)

    return execute


def selected_cases(scenario: Scenario, names: tuple[str, ...]) -> list[Case]:
    """The scenario's cases named by ``--case`` (all if none), in the scenario's order."""
    cases = scenario.cases()
    known = [c.name for c in cases]
    for name in names:
        if name not in known:
            raise SweepOptionError("--case", name, f"not a case of {scenario.id} (cases: {', '.join(known)})")
    return [c for c in cases if not names or c.name in names]


def check_varies(spec: SweepSpec, fmu_dir: Path) -> dict[str, float | None]:
    """Check that every ``--vary`` names a Real parameter of the scenario's FMUs; return their FMU start values."""
    scenario = spec.scenario
    interfaces = interfaces_of(Path(fmu_dir), {c.fmu for c in scenario.components.values()})
    defaults: dict[str, float | None] = {}
    for vary in spec.varies:
        if vary.component not in scenario.components:
            raise SweepOptionError("--vary", vary.text, f"unknown component {vary.component!r} "
                                   f"(components of {scenario.id}: {', '.join(scenario.components)})")
        fmu = scenario.components[vary.component].fmu
        table = interfaces[fmu]
        if table.get(vary.parameter) != ("parameter", "Real"):
            params = [name for name, (causality, kind) in table.items() if (causality, kind) == ("parameter", "Real")]
            raise SweepOptionError("--vary", vary.text, f"{vary.parameter!r} is not a Real parameter of FMU {fmu} "
                                   f"(its Real parameters: {', '.join(params)})")
        check_name(vary.parameter, f"FMU {fmu}", "parameter")  # it names the sweep's figure of it
        for event in scenario.events:
            if vary.target in event.scales:
                logger.warning("--vary %s: the scenario scales %s by %g at t = %g s (a relative event): each "
                               "sample's drawn value is scaled", vary.text, vary.target, event.scales[vary.target],
                               event.time)
            elif vary.target in event.values:
                logger.warning("--vary %s: the scenario sets %s to %r at t = %g s; the sampled value holds until then",
                               vary.text, vary.target, event.values[vary.target], event.time)
        md = read_model_description(str(fmu_file(scenario.components[vary.component], fmu_dir)))
        start = next(v.start for v in md.modelVariables if v.name == vary.parameter)
        defaults[vary.target] = None if start is None else float(start)
    return defaults


def nominal_values(spec: SweepSpec, cases: list[Case], fmu_dir: Path) -> tuple[dict[str, dict[str, float | None]],
                                                                                 float]:
    """Per case, the value each varied parameter would take without the sweep (preset, scenario, case); and the
    measured run time [s] of one sample (the first case run as a worker runs it, the second of two runs,
    times the cases), in this thread's CPU time: the batches the sweep is cut into do not shrink with the
    load the machine has at that moment (its other jobs, a cluster still starting).

    Raises
    ------
    SweepOptionError
        A ``--vary`` that is not a Real parameter, or a ``pct`` one without a number to scale.
    MissingFmuError, ScenarioError
        From :class:`~tcpa_fmi.orchestration.master.Master`.
    """
    runner = SampleRunner(spec.scenario, Path(fmu_dir))
    try:
        start = {case.name: runner.master.start_values(case) for case in cases}
        defaults = check_varies(spec, fmu_dir)
        nominal: dict[str, dict[str, float | None]] = {}
        for case in cases:
            values = {}
            for vary in spec.varies:
                value = start[case.name][vary.component].get(vary.parameter, defaults[vary.target])
                if vary.kind == "pct" and (isinstance(value, bool) or not isinstance(value, (int, float))):
                    raise SweepOptionError("--vary", vary.text, f"case {case.name}: {vary.target} has no number to "
                                           f"vary by a percentage (value {value!r})")
                values[vary.target] = None if value is None else float(value)
            nominal[case.name] = values
        seconds = 0.0
        for _ in range(2):  # the first also makes the plan and touches the buffers
            began = time.thread_time()
            try:
                runner.run(cases[0], {})
            except SimulationError as exc:  # the nominal values may fail; the samples are what the sweep is about
                logger.info("timing run of %s failed: %s", cases[0].name, exc)
                runner.recover()
            seconds = (time.thread_time() - began) * len(cases)
    finally:
        runner.close()
    return nominal, seconds


class PlannedBatches(Sequence):
    """Batches ``indices`` of a sweep (``size`` consecutive samples each), each planned (its samples drawn)
    when read: a sequence of :class:`~tcpa_fmi.orchestration.sweeps.execution.Batch` holding none of them."""

    def __init__(self, spec: SweepSpec, cases: list[Case], nominal: dict[str, dict[str, float | None]], size: int,
                 indices: list[int] | None = None):
        self.spec, self.cases, self.nominal, self.size = spec, cases, nominal, size
        self.indices = list(range(math.ceil(spec.samples / size))) if indices is None else indices

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        index = self.indices[i]
        varies = self.spec.varies
        samples = range(index * self.size, min((index + 1) * self.size, self.spec.samples))
        seeds, draws = draw_samples(varies, self.spec.seed, samples)
        values = np.empty((len(samples), len(self.cases), len(varies)))
        for c, case in enumerate(self.cases):
            for t, vary in enumerate(varies):
                values[:, c, t] = vary.value(draws[:, t], self.nominal[case.name].get(vary.target))
        return Batch(index, np.arange(samples.start, samples.stop, dtype=np.int64), seeds, draws, values,
                     tuple(v.target for v in varies), tuple(c.name for c in self.cases))

    def samples_in(self, index: int) -> int:
        """Samples in batch ``index``."""
        return min((index + 1) * self.size, self.spec.samples) - index * self.size


def plan_batches(spec: SweepSpec, cases: list[Case], nominal: dict[str, dict[str, float | None]],
                 size: int) -> list[Batch]:
    """Every sample with its per-case values, cut into batches of ``size`` consecutive samples."""
    return list(PlannedBatches(spec, cases, nominal, size))


def sweep_config(spec: SweepSpec, cases: list[Case], fmus: dict[str, bytes], size: int) -> dict[str, Any]:
    """The identity of a sweep, stored in ``sweep.json`` and compared by ``--resume``."""
    anywhere = dataclasses.replace(spec.scenario, path=Path(spec.scenario.id))
    return {"scenario": spec.scenario.id, "scenario_sha256": hashlib.sha256(repr(anywhere).encode()).hexdigest(),
            "vary": [v.text for v in spec.varies], "samples": spec.samples, "seed": spec.seed,
            "cases": [c.name for c in cases], "batch_size": size, "fmus": fmu_hashes(fmus)}


OUTPUT_MODULES = ("scipy.stats", "tcpa_fmi.orchestration.sweeps.figures")
"""What :func:`write_outputs` imports beyond the workers' modules: the intervals' SciPy, the figures' matplotlib."""


def import_meanwhile(modules: Sequence[str], layout: Layout, cases: Sequence[Case]) -> threading.Thread:
    """Make the client's first part (an empty one: the first ``pyarrow`` array imports pandas, where
    installed) and import ``modules`` in a thread of their own, started now: while the cluster starts and the
    batches run the client mostly waits, and the half second this takes then delays neither the first
    batches' parts nor the outputs.  A module that fails to import is left to fail where it is imported next."""
    def load() -> None:
        try:  # whatever fails here fails again, with its error, where the sweep's own thread does it
            layout.table(Batch.of(-1, [], cases, layout.targets), np.empty((0, len(layout.metrics))), {})
            for name in modules:
                importlib.import_module(name)
        except Exception as exc:
            logger.debug("preparing the outputs ahead failed: %s", exc)

    thread = threading.Thread(target=load, name="tcpa-fmi-sweep-imports", daemon=True)
    thread.start()
    return thread


def run_sweep(spec: SweepSpec, fmu_dir: Path, out_dir: Path, executor: Executor | None = None,
              resume: bool = False, progress: Callable[[int, int], None] | None = None,
              csv: bool | None = None) -> SweepResult:
    """Run a Monte Carlo sweep and write ``<out_dir>/<scenario>-sweep/``.

    Parameters
    ----------
    spec : SweepSpec
    fmu_dir : Path
        Folder of the built FMUs; they are shipped to the workers as bytes.
    out_dir : Path
        Results root.
    executor : callable, optional
        Runs the batches (default: :func:`on_dask` on a LocalCluster over the cores).
    resume : bool
        Keep the batches a previous, interrupted run of the same sweep completed and run the rest.
    progress : callable, optional
        Called with (samples done, samples in total) at the start and after each batch.
    csv : bool, optional
        Write ``samples.csv`` beside ``samples.parquet`` (default: when the sweep has at most
        :data:`CSV_MAX_RUNS` runs).

    Raises
    ------
    SweepOptionError
        A malformed option, or ``--resume`` of a different sweep.
    MissingFmuError, ScenarioError
        Missing FMUs, or a scenario that does not fit them.
    """
    if spec.samples < 1:
        raise SweepOptionError("--samples", spec.samples, "must be at least 1")
    if spec.seed < 0:
        raise SweepOptionError("--seed", spec.seed, "must be >= 0")
    scenario = spec.scenario
    cases = selected_cases(scenario, spec.cases)
    nominal, sample_seconds = nominal_values(spec, cases, fmu_dir)
    fmus = read_fmus(scenario, fmu_dir)
    store = SweepStore(inside(out_dir, Path(out_dir) / f"{scenario.id}-sweep"))
    previous = store.previous_batch_size() if resume else None
    size = previous or batch_size(spec.samples, sample_seconds)  # a resumed sweep keeps its batches
    logger.info("one sample runs in %.3f s: batches of %d samples", sample_seconds, size)
    config = sweep_config(spec, cases, fmus, size)
    every = PlannedBatches(spec, cases, nominal, size)
    done = store.start(config, resume)
    pending = PlannedBatches(spec, cases, nominal, size, [b for b in every.indices if b not in done])
    finished = sum(every.samples_in(b) for b in every.indices if b in done)
    layout = Layout.of(scenario, cases, spec.varies)

    def on_batch(batch: Batch, result: BatchResult) -> None:
        nonlocal finished
        store.write_batch(batch.index, layout.table(batch, result.metrics, result.errors))
        finished += len(batch)
        if progress is not None:
            progress(finished, spec.samples)

    if progress is not None:
        progress(finished, spec.samples)
    logger.info("%s: %d of %d batches to run", store.folder, len(pending), len(every))
    imports = import_meanwhile(OUTPUT_MODULES, layout, cases)
    (executor or on_dask())(SweepJob(scenario, tuple(cases), fmus), pending, on_batch)
    imports.join()
    write_csv = spec.samples * len(cases) <= CSV_MAX_RUNS if csv is None else csv
    return write_outputs(store, spec, cases, config, len(every), len(pending), layout, write_csv)


def write_outputs(store: SweepStore, spec: SweepSpec, cases: list[Case], config: dict[str, Any], batches: int,
                  ran_batches: int, layout: Layout, csv: bool) -> SweepResult:
    """Compact the parts into samples.parquet; write samples.csv (if ``csv``), summary.json, the figures and
    summary.md of a completed sweep."""
    folder = store.folder
    samples = store.compact(batches, layout.schema)
    if csv:
        write_samples_csv_from_parquet(folder / "samples.csv", samples, layout)
    else:  # not one of an earlier, smaller sweep in the folder
        (folder / "samples.csv").unlink(missing_ok=True)
    summary = summarize_parts(spec.scenario, cases, spec.varies, config,
                              (store.read_batch(b) for b in range(batches)), samples)
    write_json(folder / "summary.json", summary)
    # imported here: matplotlib is not needed by the workers, which import this package to run batches
    from tcpa_fmi.orchestration.sweeps.figures import plot_sweep

    figures = plot_sweep(spec.scenario, cases, spec.varies, samples, folder)
    with atomic_path(folder / "summary.md") as tmp:
        tmp.write_text(summary_markdown(summary, spec.scenario, figures), encoding="utf-8")
    return SweepResult(folder, summary, figures, ran_batches, layout, csv)
