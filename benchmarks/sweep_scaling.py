"""Sweeps of 10^3, 10^4 and 10^5 short runs on a LocalCluster of 2, beside two C loops of the same scenario.

The scenario is a one-case copy of ``ch3_2_step`` at 2 s (PI-AW, a 6 % step:
2,000 steps a run), swept with ``--vary plant.b0=pct:20 --vary plant.a0=pct:20``.
Each size runs in its own process (its peak memory is its own), which starts a
LocalCluster of 2 one-thread workers, times every batch task and every C loop
call in the workers (thread CPU time, as :mod:`sweep_worker_time` does) and runs
``run_sweep`` to its outputs (``samples.parquet``, ``samples.csv`` up to 10^4 runs,
the summary and figures).  The reference, measured right before each size:
two processes started together, each running the case for ``--loop-steps``
steps on the native loop (FMUs loaded, after a warm-up); their steps/s summed,
the best of :data:`REPEATS` repeats (on a shared machine a single measurement
drifts by a third between two sizes).  Each worker runs the first samples of
the first batch when it loads the job (start-up), so the cost per run is that
of every batch at every size.

Printed per size, with the load average at its start: the wall time (total:
cluster start, planning, simulation, outputs; of which the simulation), the
worker thread CPU per run and the C loop's share of it, the peak RSS of the
client and of each worker, and three efficiencies against the two C loops:

- margin: the C loop CPU time of a run (2,000 steps at one reference loop's rate per CPU second) over the
  worker thread CPU time of a run (both free of the machine's load);
- simulation: steps/s from the first batch submitted to the last handled, over the two loops' steps/s;
- total: steps/s of the whole sweep, start-up included, over the two loops' steps/s.

Run:  python benchmarks/sweep_scaling.py [--fmu-dir DIR] [--sizes 1000,10000,100000] [--loop-steps N]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
VARY = ("plant.b0=pct:20", "plant.a0=pct:20")
WORKERS = 2
SCENARIO = """
id = "ch3_2_short"
title = "ch3_2_step, one case (PI-AW, 6 % step) at 2 s"
stop_time = 2.0
step_size = 0.001
connections = [
    ["reference.r", "controller.r"],
    ["plant.y", "controller.y"],
    ["controller.v", "plant.v"],
]

[components.reference]
fmu = "Reference"
preset = "ch3_2"
parameters = { kind = "step", start_time = 0.2, offset = 0.0, amplitude = 6.0 }

[components.controller]
fmu = "PiController"
preset = "ch3_2"
parameters = { anti_windup = true }

[components.plant]
fmu = "TcpaPlant"
preset = "ch3_2"

[metrics]
output = "plant.y"
reference = "reference.r"
window = [0.0, 2.0]
extra = { steady_state_error = { kind = "steady_state_error", window = [1.5, 2.0] } }

[[claims]]
thesis = "PI-AW overshoots less than 0.5 %"
metric = "overshoot_pct"
check = "below"
bound = 0.5
"""
STEPS = 2000
"""Steps of one run of the scenario."""


def scenario_file(folder: Path) -> Path:
    path = folder / "ch3_2_short.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    return path


REPEATS = 3
"""Timed repeats of the two C loops before each size; the best is the baseline."""


def c_loop(fmu_dir: str, scenario: str, loop_steps: int, repeats: int, barrier, results) -> None:
    """One reference process: the case for ``loop_steps`` steps on the native loop, ``repeats`` times, each
    started with the other process's (a barrier); put (repeat, steps/s of wall, steps/s of CPU) of each."""
    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.scenario import load_scenario

    loaded = load_scenario(scenario)
    case = loaded.cases()[0]
    with Master(loaded, Path(fmu_dir)) as master:
        master.run_arrays(case, loaded.start_time + 20000 * loaded.step_size)  # warm-up
        for repeat in range(repeats):
            barrier.wait()
            began, cpu = time.perf_counter(), time.thread_time()
            master.run_arrays(case, loaded.start_time + loop_steps * loaded.step_size)
            results.put((repeat, loop_steps / (time.perf_counter() - began), loop_steps / (time.thread_time() - cpu)))


def two_c_loops(fmu_dir: Path, scenario: Path, loop_steps: int, repeats: int = REPEATS) -> tuple[float, float]:
    """Steps/s of :func:`c_loop` in two concurrent processes, summed, the best of ``repeats``: per wall second
    and per CPU second (the best of each)."""
    context = multiprocessing.get_context("spawn")
    barrier, results = context.Barrier(WORKERS), context.Queue()
    processes = [context.Process(target=c_loop, args=(str(fmu_dir), str(scenario), loop_steps, repeats, barrier,
                                                      results))
                 for _ in range(WORKERS)]
    for p in processes:
        p.start()
    rates = [results.get(timeout=600) for _ in range(repeats * WORKERS)]
    for p in processes:
        p.join()
    wall = [sum(r[1] for r in rates if r[0] == i) for i in range(repeats)]
    cpu = [sum(r[2] for r in rates if r[0] == i) for i in range(repeats)]
    return max(wall), max(cpu)


def worker_state() -> dict:
    """In a worker: its timed batches and its peak RSS [MB]."""
    import tcpa_fmi.orchestration.sweeps.execution as execution

    return {"batches": list(execution._worker_times["batches"]),
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def one_size(fmu_dir: Path, scenario: Path, samples: int) -> dict:
    """Run one sweep of ``samples`` in this process; what :func:`main` prints of it."""
    sys.path.insert(0, str(Path(__file__).parent))
    from sweep_worker_time import install_timers

    from tcpa_fmi.orchestration.scenario import load_scenario
    from tcpa_fmi.orchestration.sweeps import SweepSpec, parse_varies, run_sweep
    from tcpa_fmi.orchestration.sweeps.execution import dask_client, run_distributed

    seen: dict = {}

    def execute(job, batches, on_batch):
        with dask_client(None, WORKERS) as client:
            client.wait_for_workers(WORKERS, timeout=120)
            client.run(install_timers)
            seen["run"] = run_distributed(client, job, batches, on_batch)
            seen["workers"] = client.run(worker_state)
            seen["batches"] = len(batches)

    spec = SweepSpec(load_scenario(scenario), parse_varies(list(VARY)), samples, seed=0)
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="sweep-scaling-") as tmp:
        began = time.perf_counter()
        result = run_sweep(spec, fmu_dir, Path(tmp), executor=execute)
        total = time.perf_counter() - began
        csv = result.csv
    workers = list(seen["workers"].values())
    runs = sum(b[4] for w in workers for b in w["batches"])
    return {"samples": samples, "load": load, "total": total, "simulate": seen["run"].simulate,
            "start_up": seen["run"].start_up, "batches": seen["batches"], "runs": runs,
            "cpu_per_run": sum(b[2] for w in workers for b in w["batches"]) / runs,
            "loop_per_run": sum(b[3] for w in workers for b in w["batches"]) / runs,
            "client_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "worker_mb": [w["peak_mb"] for w in workers], "csv": csv}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build", help="native FMUs (default: %(default)s)")
    parser.add_argument("--sizes", default="1000,10000,100000", help="samples of each sweep (default: %(default)s)")
    parser.add_argument("--loop-steps", type=int, default=2_000_000,
                        help="steps of each reference C loop (default: %(default)s)")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--scenario", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_size(args.fmu_dir, args.scenario, args.one)))
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    with tempfile.TemporaryDirectory(prefix="sweep-scaling-scenario-") as tmp:
        scenario = scenario_file(Path(tmp))
        print(f"{os.cpu_count()} cores; LocalCluster of {WORKERS}; {scenario.stem}: {STEPS} steps a run, "
              f"--vary {' --vary '.join(VARY)}")
        print(f"baseline: two C loops of {args.loop_steps} steps started together, the best of {REPEATS} repeats, "
              "measured right before each size")
        rows = []
        for n in sizes:
            load = os.getloadavg()[0]
            loops, loops_cpu = two_c_loops(args.fmu_dir, scenario, args.loop_steps)
            print(f"  before {n} samples: {loops / 1e6:.2f} M steps/s wall, {loops_cpu / 1e6:.2f} M steps/s of CPU "
                  f"(load average {load:.2f})")
            out = subprocess.run([sys.executable, __file__, "--one", str(n), "--fmu-dir", str(args.fmu_dir),
                                  "--scenario", str(scenario)], capture_output=True, text=True, check=True)
            rows.append({**json.loads(out.stdout.strip().splitlines()[-1]), "loops": loops, "loops_cpu": loops_cpu})
    print(f"\n{'samples':>8} {'load':>6} {'total s':>8} {'sim s':>7} {'start s':>7} {'CPU/run ms':>10} "
          f"{'loop %':>6} {'client MB':>9} {'workers MB':>13} {'margin':>7} {'sim':>6} {'total':>6} csv")
    for r in rows:
        margin, sim, total = efficiencies(r, r["loops"], STEPS / (r["loops_cpu"] / WORKERS))
        print(f"{r['samples']:>8} {r['load']:>6.2f} {r['total']:>8.2f} {r['simulate']:>7.2f} {r['start_up']:>7.2f} "
              f"{r['cpu_per_run'] * 1e3:>10.3f} {100 * r['loop_per_run'] / r['cpu_per_run']:>5.1f}% "
              f"{r['client_mb']:>9.0f} {'/'.join(f'{m:.0f}' for m in r['worker_mb']):>13} "
              f"{margin:>6.1f}% {sim:>5.1f}% {total:>5.1f}% {'yes' if r['csv'] else 'no'}")
    print_spreads(rows)


def efficiencies(row: dict, loops: float, one_loop_run: float) -> tuple[float, float, float]:
    """A size's margin, simulation and total efficiency [%] (the module docstring's), from its ``row`` (runs,
    cpu_per_run, simulate, total), ``loops`` [steps/s] of the two C loops and ``one_loop_run`` [s] of CPU of a
    run in one C loop."""
    runs = row.get("runs", row["samples"])
    return (100 * one_loop_run / row["cpu_per_run"], 100 * runs * STEPS / row["simulate"] / loops,
            100 * runs * STEPS / row["total"] / loops)


def print_spreads(rows: list[dict]) -> None:
    """The spreads over the sizes of the cost per run and of the peak memory, beside their targets."""
    cpu = [r["cpu_per_run"] for r in rows]
    client = [r["client_mb"] for r in rows]
    workers = [m for r in rows for m in r["worker_mb"]]
    print(f"\ncost per run (worker thread CPU) spread {100 * (max(cpu) / min(cpu) - 1):.1f} % (target <= 10 %); "
          f"client peak RSS spread {100 * (max(client) / min(client) - 1):.1f} %, "
          f"worker peak RSS spread {100 * (max(workers) / min(workers) - 1):.1f} % (targets <= 20 %)")

if __name__ == "__main__":
    main()
