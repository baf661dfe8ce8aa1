"""Sweep throughput of ``ch3_2_step`` beside two concurrent C loops of the same scenario, in one run.

Measured one after the other, on the native FMUs of ``--fmu-dir``:

1. **two C loops** (the reference), before and after each sweep: two processes, started together, each
   running every case of ch3_2_step once on the native loop
   (``Master(loop="native")``, FMUs loaded once) for ``--loop-steps`` steps per
   case, after a warm-up run; their steps/s summed.  A case this long spends
   its time in the C loop, not in the run's set-up.
2. **LocalCluster sweep**: ``run_sweep`` of ``--samples`` samples of
   ``--vary plant.b0=pct:20 --vary plant.a0=pct:20`` (every case, 20 000 steps
   each) on a LocalCluster of 2 worker processes.
3. **scheduler sweep**: the same on ``dask scheduler`` + 2 ``dask worker
   --nthreads 1 --no-nanny`` processes started from this venv's ``dask`` CLI.
   Its cluster time includes the processes' start.
4. **a worker's run, split**: in this process, the thread CPU time of one
   sample's runs (every case, as a worker runs them: :class:`SampleRunner`)
   and of the C loop inside them (``NativeSegments`` timed around each call):
   what a run costs besides the loop, free of the machine's load.
5. with ``--baseline DIR``: ``python -m tcpa_fmi sweep`` of the same sweep
   with the code and FMUs of the checkout DIR (e.g. the commit the issue
   measures against), then this checkout's, on a LocalCluster of 2: wall time
   of the whole command (start-up, simulation, samples.csv, summary, figures).

For each sweep it prints the start-up (cluster started; job shipped to and
loaded on every worker), the simulation (batches submitted to the last one
handled), the rest (planning in the client; samples.csv, summary and
figures), steps/s and the efficiency against the two C loops: simulation only,
and with the start-up.  A step is one ``fmi2DoStep`` of the three FMUs.  Both
sweeps' samples.csv must be byte-identical.

Run:  python benchmarks/sweep_throughput.py [--fmu-dir DIR] [--samples N] [--baseline DIR]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.sweeps import SweepSpec, parse_varies, run_sweep
from tcpa_fmi.orchestration.sweeps.execution import dask_client, run_distributed

REPO = Path(__file__).resolve().parents[1]
SCENARIO = "ch3_2_step"
VARY = ("plant.b0=pct:20", "plant.a0=pct:20")
WORKERS = 2


def c_loop(fmu_dir: str, loop_steps: int, barrier, results) -> None:
    """One reference process: every case for ``loop_steps`` steps on the native loop; put its steps/s."""
    scenario = load_scenario(SCENARIO)
    stop = scenario.start_time + loop_steps * scenario.step_size
    with Master(scenario, Path(fmu_dir)) as master:
        cases = scenario.cases()
        master.run_arrays(cases[0], stop)  # warm-up: library loaded, caches filled
        barrier.wait()
        began = time.perf_counter()
        for case in cases:
            master.run_arrays(case, stop)
        results.put(len(cases) * loop_steps / (time.perf_counter() - began))


def two_c_loops(fmu_dir: Path, loop_steps: int) -> float:
    """Steps/s of :func:`c_loop` in ``WORKERS`` concurrent processes, summed."""
    context = multiprocessing.get_context("spawn")
    barrier, results = context.Barrier(WORKERS), context.Queue()
    processes = [context.Process(target=c_loop, args=(str(fmu_dir), loop_steps, barrier, results))
                 for _ in range(WORKERS)]
    for p in processes:
        p.start()
    rates = [results.get(timeout=600) for _ in processes]
    for p in processes:
        p.join()
    return sum(rates)


@dataclass
class SweepTimes:
    """Wall time [s] of one sweep by phase, and its steps."""

    cluster: float = 0.0
    start_up: float = 0.0
    simulate: float = 0.0
    total: float = 0.0
    steps: int = 0
    reference: float = 0.0
    """Steps/s of the two C loops around this sweep."""

    @property
    def rest(self) -> float:
        return self.total - self.cluster - self.start_up - self.simulate


def timed_sweep(fmu_dir: Path, out: Path, samples: int, scheduler: str | None) -> SweepTimes:
    """Run the sweep with a timing executor; return its phases."""
    times = SweepTimes()

    def execute(job, batches, on_batch):
        began = time.perf_counter()
        with dask_client(scheduler, None if scheduler else WORKERS) as client:
            client.wait_for_workers(WORKERS, timeout=120)
            times.cluster = time.perf_counter() - began
            run = run_distributed(client, job, batches, on_batch)
        times.start_up, times.simulate = run.start_up, run.simulate

    scenario = load_scenario(SCENARIO)
    spec = SweepSpec(scenario, parse_varies(list(VARY)), samples, seed=0)
    began = time.perf_counter()
    result = run_sweep(spec, fmu_dir, out, executor=execute)
    times.total = time.perf_counter() - began
    n_steps = round((scenario.stop_time - scenario.start_time) / scenario.step_size)
    times.steps = len(result.rows) * n_steps
    failed = sum(1 for r in result.rows if r["error"])
    if failed:
        raise RuntimeError(f"{failed} runs of the sweep failed: {result.rows[0]['error']}")
    return times


def run_split(fmu_dir: Path, samples: int = 3) -> tuple[float, float, int]:
    """Thread CPU time [s] per run of ``samples`` samples of every case (after one to warm up), and of the
    C loop in it; and the runs."""
    import tcpa_fmi.orchestration.native_loop as native_loop
    from tcpa_fmi.orchestration.sweeps.runner import SampleRunner
    from tcpa_fmi.orchestration.sweeps.sampling import case_values, draw_sample

    scenario = load_scenario(SCENARIO)
    varies = parse_varies(list(VARY))
    in_loop = [0.0]
    call = native_loop.NativeSegments.__call__

    def timed(self, *args):
        began = time.thread_time()
        try:
            return call(self, *args)
        finally:
            in_loop[0] += time.thread_time() - began

    runner = SampleRunner(scenario, fmu_dir)
    try:
        nominal = {c.name: {v.target: runner.master.start_values(c)[v.component][v.parameter] for v in varies}
                   for c in scenario.cases()}
        native_loop.NativeSegments.__call__ = timed
        total, runs = 0.0, 0
        for index in range(samples + 1):
            sample = draw_sample(varies, 0, index)
            if index == 1:
                in_loop[0] = 0.0
            began = time.thread_time()
            for case in scenario.cases():
                runner.run(case, case_values(varies, sample, nominal[case.name]))
            if index >= 1:
                total += time.thread_time() - began
                runs += len(scenario.cases())
    finally:
        native_loop.NativeSegments.__call__ = call
        runner.close()
    return total / runs, in_loop[0] / runs, runs


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def dask_cluster(folder: Path):
    """``dask scheduler`` + ``WORKERS`` ``dask worker`` processes of this venv; yields (address, seconds until
    every worker was connected)."""
    from distributed import Client

    began = time.perf_counter()
    dask = Path(sys.executable).with_name("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": folder}
    processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                   "--no-dashboard"], **quiet)]
    try:
        for i in range(WORKERS):
            processes.append(subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--no-nanny",
                                               "--no-dashboard", "--local-directory", str(folder / f"worker{i}")],
                                              **quiet))
        with Client(address, timeout=60) as client:
            client.wait_for_workers(WORKERS, timeout=120)
        yield address, time.perf_counter() - began
    finally:
        for p in reversed(processes):
            p.terminate()
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def cli_wall(python: str, code: Path, fmu_dir: Path, out: Path, samples: int) -> float:
    """Wall time [s] of ``python -m tcpa_fmi sweep`` with the code of checkout ``code`` (in its own
    environment, :mod:`checkouts`; ``python`` is ignored for a checkout that is installed into one)."""
    from checkouts import cli, one_package

    command, env = cli(code)
    if not one_package(code):
        command[0] = python
    args = [*command, "sweep", SCENARIO, *(a for v in VARY for a in ("--vary", v)),
            "--samples", str(samples), "--workers", str(WORKERS), "--fmu-dir", str(fmu_dir), "--out", str(out)]
    began = time.perf_counter()
    subprocess.run(args, cwd=code, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build",
                        help="native FMUs (default: %(default)s)")
    parser.add_argument("--samples", type=int, default=200, help="samples of each sweep (default: %(default)s)")
    parser.add_argument("--loop-steps", type=int, default=200_000,
                        help="steps per case of each reference C loop (default: %(default)s)")
    parser.add_argument("--baseline", type=Path, metavar="DIR",
                        help="also time the sweep command of the checkout DIR and of this one")
    parser.add_argument("--baseline-python", default=sys.executable,
                        help="Python that runs DIR's code (default: this one)")
    parser.add_argument("--baseline-fmu-dir", type=Path, help="FMUs of DIR (default: DIR/fmus/build)")
    args = parser.parse_args()

    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"two C loops: {WORKERS} processes, every case of {SCENARIO}, {args.loop_steps} steps each, "
          "measured before and after each sweep (the machine's load changes)")
    with tempfile.TemporaryDirectory(prefix="sweep-throughput-") as tmp:
        tmp = Path(tmp)
        before = two_c_loops(args.fmu_dir, args.loop_steps)
        local = timed_sweep(args.fmu_dir, tmp / "local", args.samples, None)
        between = two_c_loops(args.fmu_dir, args.loop_steps)
        with dask_cluster(tmp) as (address, launch):
            remote = timed_sweep(args.fmu_dir, tmp / "remote", args.samples, address)
        after = two_c_loops(args.fmu_dir, args.loop_steps)
        remote.cluster += launch  # the processes' start, before the sweep connects
        remote.total += launch
        local.reference, remote.reference = (before + between) / 2, (between + after) / 2
        reference = (before + between + after) / 3
        print(f"  {before:,.0f}, {between:,.0f}, {after:,.0f} steps/s")
        csv = [tmp / where / f"{SCENARIO}-sweep" / "samples.csv" for where in ("local", "remote")]
        identical = csv[0].read_bytes() == csv[1].read_bytes()
        print(f"\nsweep of {args.samples} samples ({', '.join(VARY)}), {local.steps:,} steps; "
              f"samples.csv identical on both: {identical}")
        print(f"{'executor':<34} {'cluster s':>9} {'start-up s':>10} {'simulate s':>10} {'rest s':>7} "
              f"{'steps/s':>11} {'efficiency':>10} {'with start-up':>13}")
        for name, t in ((f"LocalCluster, {WORKERS} workers", local),
                        (f"dask scheduler + {WORKERS} workers", remote)):
            rate = t.steps / t.simulate
            with_start = t.steps / (t.cluster + t.start_up + t.simulate)
            print(f"{name:<34} {t.cluster:>9.2f} {t.start_up:>10.2f} {t.simulate:>10.2f} {t.rest:>7.2f} "
                  f"{rate:>11,.0f} {rate / t.reference:>10.1%} {with_start / t.reference:>13.1%}")
        print("efficiency: steps/s over the mean of the two C loops measured just before and after the sweep")
        per_run, in_loop, runs = run_split(args.fmu_dir)
        print(f"\na worker's run (thread CPU time, mean of {runs} runs in this process): {per_run * 1e3:.3f} ms, "
              f"of which the C loop {in_loop * 1e3:.3f} ms ({in_loop / per_run:.1%}), the rest (plan, FMI set-up, "
              f"metrics) {(per_run - in_loop) * 1e3:.3f} ms")
        if args.baseline is not None:
            print(f"\nwhole `sweep` command, LocalCluster of {WORKERS}, wall (steps/s over the wall, share of "
                  "the mean of the two C loops):")
            baseline_fmus = args.baseline_fmu_dir or args.baseline / "fmus" / "build"
            for name, python, code, fmus in (
                    (f"baseline {args.baseline}", args.baseline_python, args.baseline, baseline_fmus),
                    ("this checkout", sys.executable, REPO, args.fmu_dir)):
                wall = cli_wall(python, code, fmus, tmp / f"cli-{len(name)}", args.samples)
                print(f"  {name:<40} {wall:7.1f} s  {local.steps / wall:>11,.0f} steps/s  "
                      f"{local.steps / wall / reference:6.1%}")
        if not identical:
            raise SystemExit("the two sweeps' samples.csv differ")


if __name__ == "__main__":
    main()
