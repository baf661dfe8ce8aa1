"""Many scenarios in one pool of worker processes: each scenario one task, each run of an FRA one task, longest first.

``tcpa-fmi reproduce`` ran the FRA first (its sine runs over every core),
then the other scenarios in a second pool: the FRA's last long runs left
cores idle, and each pool started and imported its workers anew. Here one
pool of ``jobs`` workers takes every task, in three groups, each longest
first (longest processing time first keeps the cores busy to the end):

1. scenarios with an identification (the longest single tasks),
2. the FRA runs: an FRA's CSV, metrics and plots are written in this
   process as soon as its last run is in, while the workers go on with the
   other scenarios (run last, the FRA left this process drawing its plots
   with every worker idle: 0.9 s of a 10 s ``reproduce``),
3. the other scenarios, most co-simulation steps first.

A worker loads an FRA's FMUs on its first run of it and keeps them for the
next (:func:`tcpa_fmi.orchestration.fra.run_point_in_worker`). Where the platform
can ``fork``, the workers are forked from this process (its imports and
loaded fonts come along: no worker imports matplotlib again); they
are started before any thread (the progress bar's) is, as forking is only
safe then. Each worker's BLAS gets its share of the cores
(:func:`~tcpa_fmi.orchestration.worker_threads.share_cores`).
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Callable

from tcpa_fmi.orchestration.fra import FraPoint, finish_fra_scenario, fra_task_steps, fra_tasks, run_point_in_worker
from tcpa_fmi.orchestration.runner import ScenarioRun
from tcpa_fmi.orchestration.scenario import Scenario
from tcpa_fmi.orchestration.worker_threads import share_cores


def _start_method() -> str:
    return "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"


def _scenario_steps(scenario: Scenario) -> float:
    return len(scenario.cases()) * scenario.stop_time / scenario.step_size


def run_pooled(scenarios: list[Scenario], fmu_dir: Path, out: Path, loop: str, jobs: int,
               run_scenario: Callable[..., ScenarioRun], on_progress: Callable[[int], None] | None = None,
               before_wait: Callable[[], None] | None = None) -> list[ScenarioRun]:
    """Run ``scenarios`` (FRA or not) in one pool of ``jobs`` workers; return their runs in the order given.

    Parameters
    ----------
    scenarios : list of Scenario
    fmu_dir : Path
        Folder of built FMUs.
    out : Path
        Results root.
    loop : {"native", "python"}
        The master's loop.
    jobs : int
        Worker processes.
    run_scenario : callable
        ``run_scenario(scenario, fmu_dir, out, None, None, loop)`` runs a non-FRA scenario in a
        worker and returns its ScenarioRun (importable at module level, to reach the workers).
    on_progress : callable, optional
        Called with the number of cases (or FRA runs) a finished task completed.
    before_wait : callable, optional
        Called once the workers are started and every task is queued (start a progress display
        here: its thread then does not exist when the workers are forked).

    A non-FRA scenario's run is that of ``run_scenario``; an FRA's ``simulate`` is the
    sum of its runs' wall times in the workers (their FMUs loaded included), its other
    phases those of :func:`tcpa_fmi.orchestration.fra.finish_fra_scenario` in this process.
    """
    tasks = []  # (expected steps, rank, submit arguments, what it is)
    for scenario in scenarios:
        if scenario.fra is not None:
            for amplitude, offset, f in fra_tasks(scenario):
                tasks.append((fra_task_steps(scenario, f), 1, (run_point_in_worker, str(scenario.path), str(fmu_dir),
                                                               loop, amplitude, offset, f), scenario))
        else:
            rank = 0 if scenario.identify is not None else 2
            tasks.append((_scenario_steps(scenario), rank, (run_scenario, scenario, fmu_dir, out, None, None, loop),
                          scenario))
    tasks.sort(key=lambda task: (task[1], -task[0]))
    fra_left = {s.id: len(fra_tasks(s)) for s in scenarios if s.fra is not None}
    fra_points: dict[str, list[FraPoint]] = {sid: [] for sid in fra_left}
    fra_time = dict.fromkeys(fra_left, 0.0)
    runs: dict[str, ScenarioRun] = {}
    context = multiprocessing.get_context(_start_method())
    pool = ProcessPoolExecutor(max(1, jobs), mp_context=context, initializer=share_cores, initargs=(max(1, jobs),))
    try:
        pending: dict[Future, Scenario] = {pool.submit(*args): scenario for _, _, args, scenario in tasks}
        if before_wait is not None:
            before_wait()
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                scenario = pending.pop(future)
                if scenario.fra is None:
                    runs[scenario.id] = future.result()
                    if on_progress is not None:
                        on_progress(len(scenario.cases()))
                    continue
                point, seconds = future.result()
                fra_points[scenario.id].append(point)
                fra_time[scenario.id] += seconds
                fra_left[scenario.id] -= 1
                if on_progress is not None:
                    on_progress(1)
                if not fra_left[scenario.id]:
                    runs[scenario.id] = finish_fra_scenario(scenario, fra_points[scenario.id], out,
                                                            {"simulate": fra_time[scenario.id]})
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return [runs[s.id] for s in scenarios]
