"""Where a sweep's CPU time goes on a dask cluster, measured inside the workers: free of the machine's load.

Runs ``run_sweep`` of ch3_2_step (``--vary plant.b0=pct:20 --vary
plant.a0=pct:20``) on a LocalCluster of 2 workers, or on the cluster at
``--scheduler``, after patching, in every worker, :func:`run_batch_with` and
``NativeSegments.__call__`` to add up their thread CPU time.  It prints, for the
simulation (batches submitted to the last one handled):

- per worker: its batches and runs; the wall and thread CPU time [s] of its
  batch tasks, of which in the C loop (share of the task CPU; per run [ms]);
  the process's CPU time besides the tasks (event loop, heartbeats, the
  profiler if running); minor page faults per run; the wall time between its
  batches and after its last one;
- the CPU time [s] of the client's process (with a LocalCluster, the scheduler
  too) and of the scheduler's, which on a machine with as many cores as
  workers is taken from the workers.

What :mod:`sweep_throughput` measures in one process (its item 4) is the run
without the worker: a worker's own costs (allocator settings, the profiler,
the event loop) show here only.

Run:  python benchmarks/sweep_worker_time.py [--fmu-dir DIR] [--samples N] [--scenario ID|PATH]
      [--scheduler tcp://HOST:PORT]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import psutil

from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.sweeps import SweepSpec, parse_varies, run_sweep
from tcpa_fmi.orchestration.sweeps.execution import dask_client, run_distributed

REPO = Path(__file__).resolve().parents[1]
SCENARIO = "ch3_2_step"
VARY = ("plant.b0=pct:20", "plant.a0=pct:20")
WORKERS = 2


def install_timers() -> None:
    """In a worker: time every batch and every C loop call (thread CPU); once per process.  The samples a
    worker runs when it loads a job (:func:`~tcpa_fmi.orchestration.sweeps.execution.load_on_worker`: start-up)
    are timed into ``"warm_up"``, the batches into ``"batches"``."""
    import tcpa_fmi.orchestration.native_loop as native_loop
    import tcpa_fmi.orchestration.sweeps.execution as execution

    if hasattr(execution, "_worker_times"):
        return
    times = execution._worker_times = {"batches": [], "warm_up": [], "loop": 0.0, "loading": False}
    run_batch_with, call = execution.run_batch_with, native_loop.NativeSegments.__call__
    load_on_worker = execution.load_on_worker

    def timed_call(self, *args):
        began = time.thread_time()
        try:
            return call(self, *args)
        finally:
            times["loop"] += time.thread_time() - began

    def timed_batch(cache, job, batch):
        wall, cpu, loop = time.perf_counter(), time.thread_time(), times["loop"]
        result = run_batch_with(cache, job, batch)
        times["warm_up" if times["loading"] else "batches"].append(
            (wall, time.perf_counter(), time.thread_time() - cpu, times["loop"] - loop, len(batch) * len(job.cases)))
        return result

    def timed_load(*args):
        times["loading"] = True
        try:
            return load_on_worker(*args)
        finally:
            times["loading"] = False

    execution.run_batch_with = timed_batch
    execution.load_on_worker = timed_load
    native_loop.NativeSegments.__call__ = timed_call


def worker_state() -> dict:
    """In a worker: its batches so far, process CPU time [s], minor page faults and clock."""
    import resource

    import tcpa_fmi.orchestration.sweeps.execution as execution

    cpu = psutil.Process().cpu_times()
    return {"batches": list(execution._worker_times["batches"]), "cpu": cpu.user + cpu.system,
            "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt, "now": time.perf_counter()}


def process_cpu(pid: int) -> float:
    cpu = psutil.Process(pid).cpu_times()
    return cpu.user + cpu.system


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build",
                        help="native FMUs (default: %(default)s)")
    parser.add_argument("--samples", type=int, default=200, help="samples (default: %(default)s)")
    parser.add_argument("--scenario", default=SCENARIO, help="scenario id or .toml path (default: %(default)s)")
    parser.add_argument("--scheduler", help="tcp://HOST:PORT of a running dask scheduler (default: a LocalCluster)")
    args = parser.parse_args()
    seen: dict = {}

    def execute(job, batches, on_batch):
        with dask_client(args.scheduler, None if args.scheduler else WORKERS) as client:
            client.wait_for_workers(WORKERS, timeout=120)
            client.run(install_timers)
            before = client.run(worker_state)
            scheduler = client.run_on_scheduler(os.getpid)
            scheduler_cpu, client_cpu = process_cpu(scheduler), process_cpu(os.getpid())
            run = run_distributed(client, job, batches, on_batch)
            seen.update(run=run, before=before, after=client.run(worker_state), batches=len(batches),
                        scheduler_cpu=process_cpu(scheduler) - scheduler_cpu,
                        client_cpu=process_cpu(os.getpid()) - client_cpu, same=scheduler == os.getpid())

    scenario = load_scenario(args.scenario)
    spec = SweepSpec(scenario, parse_varies(list(VARY)), args.samples, seed=0)
    print(f"{os.cpu_count()} cores, load average {', '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"{'scheduler ' + args.scheduler if args.scheduler else f'LocalCluster of {WORKERS}'}")
    with tempfile.TemporaryDirectory(prefix="sweep-worker-time-") as tmp:
        run_sweep(spec, args.fmu_dir, Path(tmp), executor=execute)
    run = seen["run"]
    print(f"{args.samples} samples in {seen['batches']} batches: start-up {run.start_up:.2f} s, "
          f"simulate {run.simulate:.2f} s (wall)")
    if seen["same"]:
        print(f"client and scheduler (one process) CPU during the sweep: {seen['client_cpu']:.2f} s")
    else:
        print(f"client CPU during the sweep: {seen['client_cpu']:.2f} s, scheduler CPU: {seen['scheduler_cpu']:.2f} s")
    for address, state in seen["after"].items():
        start = seen["before"][address]
        batches = sorted(state["batches"][len(start["batches"]):])
        runs = sum(b[4] for b in batches)
        wall, cpu, loop = (sum(b[1] - b[0] for b in batches), sum(b[2] for b in batches),
                           sum(b[3] for b in batches))
        besides = state["cpu"] - start["cpu"] - cpu
        gaps = sum(max(0.0, b[0] - a[1]) for a, b in zip(batches, batches[1:]))
        print(f"{address}: {len(batches)} batches, {runs} runs; tasks {wall:.2f} s wall, {cpu:.2f} s thread CPU, "
              f"of which the C loop {loop:.2f} s ({loop / cpu:.1%}; per run {cpu / runs * 1e3:.3f} ms, "
              f"C loop {loop / runs * 1e3:.3f} ms); process CPU besides the tasks {besides:.2f} s; "
              f"minor faults per run {(state['faults'] - start['faults']) / runs:.1f}; "
              f"between batches {gaps:.2f} s, after the last {state['now'] - batches[-1][1]:.2f} s")


if __name__ == "__main__":
    main()
