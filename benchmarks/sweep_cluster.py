"""Sweeps of 10^3, 10^4 and 10^5 short runs through ``tcpa-fmi sweep --scheduler`` on a ``dask scheduler`` and
two ``dask worker`` processes, beside two C loops of the same scenario; then a worker killed mid-sweep.

What a cluster user runs: ``dask scheduler --scheduler-file F`` and two ``dask worker --scheduler-file F
--nthreads 1 --nworkers 1`` (with their nanny, the default), then ``tcpa-fmi sweep SCENARIO --vary ...
--samples N --scheduler ADDRESS`` for each size, a new client process each time against the same long-lived
workers.  The scenario, its ``--vary`` and the reference (two concurrent C loops, before and after the sweeps)
are :mod:`sweep_scaling`'s.  The workers' batches and C loop calls are timed in worker thread CPU time
(:func:`sweep_worker_time.install_timers`, installed once on each worker before the sweeps).

Printed per size, with the load average at its start: the command's wall time (its Python start-up, connection,
shipping and loading the FMUs, simulation, outputs) and of it the simulation (first batch started to last
ended, on the workers' clocks), the worker thread CPU per run and the C loop's share, the workers' process CPU
per run (psutil: besides the tasks, the event loop and the heartbeats), the peak RSS of the client (the
``tcpa-fmi sweep`` process, from ``wait4``) and of each worker during that size (the kernel's high-water mark
``VmHWM``, reset through ``/proc/PID/clear_refs`` before each size) with each worker's RSS growth over the
size, and the efficiencies of :mod:`sweep_scaling` (margin, simulation, total) against the two C loops.

The kill run: a new cluster of two ``dask worker --no-nanny`` processes (nothing restarts a killed one, so the
sweep finishes on the surviving worker), a sweep of ``--kill`` runs uninterrupted, then the same sweep with
one worker SIGKILLed once half of its batches' parts are on disk; ``samples.parquet`` must hold every
(sample, case) exactly once and equal the uninterrupted run's, value for value.

Run:  python benchmarks/sweep_cluster.py [--fmu-dir DIR] [--sizes 1000,10000,100000] [--kill 10000]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Self

import cloudpickle
import psutil

sys.path.insert(0, str(Path(__file__).parent))
import sweep_worker_time
from sweep_scaling import REPO, STEPS, VARY, WORKERS, efficiencies, print_spreads, scenario_file, two_c_loops

BIN = Path(sys.executable).parent
SEED = 0

# the workers do not have benchmarks/ on their path: the timers travel by value
cloudpickle.register_pickle_by_value(sweep_worker_time)


class Cluster:
    """A ``dask scheduler`` on a free port (``--scheduler-file``) and two one-thread ``dask worker`` processes.

    Parameters
    ----------
    folder : Path
        Where the scheduler file, the workers' local directories and the processes' logs go.
    nanny : bool
        Start the workers with their nanny (the default of ``dask worker``), which restarts a dead worker.
    """

    def __init__(self, folder: Path, nanny: bool = True) -> None:
        self.folder = folder
        self.nanny = nanny
        self.processes: list[subprocess.Popen] = []
        self.address = ""

    def __enter__(self) -> Self:
        from distributed import Client

        try:
            scheduler_file = self.folder / "scheduler.json"
            self._start("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                      "--scheduler-file", str(scheduler_file)])
            deadline = time.monotonic() + 60
            while not scheduler_file.exists():
                if time.monotonic() > deadline or self.processes[0].poll() is not None:
                    raise RuntimeError(f"dask scheduler did not start: {self.log('scheduler')}")
                time.sleep(0.05)
            time.sleep(0.1)  # the file is written whole once it exists, but let it close
            self.address = json.loads(scheduler_file.read_text())["address"]
            for i in range(WORKERS):
                self._start(f"worker{i}", ["worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1",
                                           "--nworkers", "1", "--no-dashboard", "--name", f"worker{i}",
                                           "--local-directory", str(self.folder / f"worker{i}"),
                                           "--nanny" if self.nanny else "--no-nanny"])
            self.client = Client(self.address, timeout=60)
            self.client.wait_for_workers(WORKERS, timeout=120)
        except BaseException:
            self.close()
            raise
        return self

    def _start(self, name: str, args: list[str]) -> None:
        with (self.folder / f"{name}.log").open("wb") as log:
            self.processes.append(subprocess.Popen([str(BIN / "dask"), *args], stdout=log, stderr=subprocess.STDOUT,
                                                   cwd=self.folder))

    def log(self, name: str) -> str:
        return (self.folder / f"{name}.log").read_text(errors="replace")[-2000:]

    def worker_pids(self) -> dict[str, int]:
        """Worker address -> pid of the worker process (the nanny's child with a nanny)."""
        return self.client.run(os.getpid)

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the client, then stop the workers and the scheduler (SIGTERM, SIGKILL after 15 s)."""
        client = getattr(self, "client", None)
        if client is not None:
            try:
                client.close()
            except OSError as exc:  # the scheduler may be gone already
                print(f"closing the client: {exc}", file=sys.stderr)
        for process in reversed(self.processes):
            if process.poll() is None:
                process.terminate()
        for process in reversed(self.processes):
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def take_batches() -> list:
    """In a worker: the batches timed since the last call (and forget them)."""
    from tcpa_fmi.orchestration.sweeps import execution

    batches = list(execution._worker_times["batches"])
    execution._worker_times["batches"].clear()
    return batches


def vm_hwm(pid: int) -> float:
    """Peak RSS of process ``pid`` since its start or its last :func:`reset_hwm` [MB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmHWM in /proc/{pid}/status")


def reset_hwm(pid: int) -> None:
    """Reset the peak RSS of process ``pid`` to its current RSS (Linux 4.0+)."""
    Path(f"/proc/{pid}/clear_refs").write_text("5")


def process_cpu(pid: int) -> float:
    cpu = psutil.Process(pid).cpu_times()
    return cpu.user + cpu.system


def sweep_command(scenario: Path, samples: int, address: str, fmu_dir: Path, out: Path) -> list[str]:
    """The ``tcpa-fmi sweep`` command a cluster user runs."""
    return [str(BIN / "tcpa-fmi"), "sweep", str(scenario), *(a for v in VARY for a in ("--vary", v)),
            "--samples", str(samples), "--seed", str(SEED), "--scheduler", address, "--fmu-dir", str(fmu_dir),
            "--out", str(out)]


def run_command(command: list[str], folder: Path, watch=None) -> tuple[float, float, str]:
    """Run ``command`` (output to files in ``folder``), calling ``watch()`` every 20 ms while it runs.

    Returns
    -------
    wall : float
        [s]
    peak_mb : float
        The command's peak RSS (``wait4``'s ``ru_maxrss``) [MB].
    stdout : str

    Raises
    ------
    RuntimeError
        If the command fails (its stderr's end in the message).
    """
    out, err = folder / "stdout.txt", folder / "stderr.txt"
    folder.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    with out.open("wb") as o, err.open("wb") as e:
        process = subprocess.Popen(command, stdout=o, stderr=e, cwd=folder)
    while True:
        pid, status, usage = os.wait4(process.pid, os.WNOHANG if watch else 0)
        if pid:
            break
        watch()
        time.sleep(0.02)
    wall = time.perf_counter() - began
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode:
        raise RuntimeError(f"{' '.join(command)} exited {process.returncode}: "
                           f"{err.read_text(errors='replace')[-3000:]}")
    return wall, usage.ru_maxrss / 1024, out.read_text()


def one_size(cluster: Cluster, scenario: Path, samples: int, fmu_dir: Path, folder: Path) -> dict:
    """One ``tcpa-fmi sweep`` of ``samples`` on ``cluster``; what :func:`main` prints of it."""
    pids = cluster.worker_pids()
    for pid in pids.values():
        reset_hwm(pid)
    rss = {a: psutil.Process(p).memory_info().rss / 2**20 for a, p in pids.items()}
    cpu = {a: process_cpu(p) for a, p in pids.items()}
    load = os.getloadavg()[0]
    wall, client_mb, stdout = run_command(sweep_command(scenario, samples, cluster.address, fmu_dir, folder),
                                          folder)
    if cluster.worker_pids() != pids:
        raise RuntimeError(f"the workers changed during the sweep of {samples} samples")
    batches = [b for bs in cluster.client.run(take_batches).values() for b in bs]
    runs = sum(b[4] for b in batches)
    if runs != samples:  # one case: a run per sample; a batch run twice would show here
        raise RuntimeError(f"the workers ran {runs} runs for {samples} samples")
    return {"samples": samples, "load": load, "total": wall, "client_mb": client_mb,
            "simulate": max(b[1] for b in batches) - min(b[0] for b in batches), "batches": len(batches),
            "cpu_per_run": sum(b[2] for b in batches) / runs, "loop_per_run": sum(b[3] for b in batches) / runs,
            "process_cpu_per_run": sum(process_cpu(p) - cpu[a] for a, p in pids.items()) / runs,
            "worker_mb": [vm_hwm(p) for p in pids.values()],
            "growth_mb": [psutil.Process(p).memory_info().rss / 2**20 - rss[a] for a, p in pids.items()],
            "said": " ".join(stdout.split()).split(";")[0]}


def every_run_once(samples: Path, n_samples: int) -> tuple[bool, str]:
    """Whether ``samples.parquet`` holds each sample of a one-case sweep exactly once, and what it holds."""
    import pyarrow.parquet as pq

    indices = pq.read_table(samples, columns=["sample"]).column("sample").to_pylist()
    ok = len(indices) == len(set(indices)) == n_samples and sorted(indices) == list(range(n_samples))
    return ok, f"{len(indices)} rows, {len(set(indices))} distinct samples of {n_samples}"


def same_rows(a: Path, b: Path) -> bool:
    """Equal schemas and values of two ``samples.parquet``, rows sorted by (sample, case), NaN equal to NaN."""
    import pyarrow.parquet as pq

    tables = [pq.read_table(p).sort_by([("sample", "ascending"), ("case", "ascending")]) for p in (a, b)]
    return tables[0].schema == tables[1].schema and \
        json.dumps(tables[0].to_pydict()) == json.dumps(tables[1].to_pydict())


def kill_run(scenario: Path, samples: int, fmu_dir: Path, folder: Path) -> None:
    """The sweep on two ``--no-nanny`` workers uninterrupted, then with one SIGKILLed at half; print the check."""
    with Cluster(folder, nanny=False) as cluster:
        pids = cluster.worker_pids()
        cluster.client.run(sweep_worker_time.install_timers)
        print(f"\nkill run: dask scheduler + {WORKERS} dask worker --no-nanny at {cluster.address}, "
              f"{samples} runs (load average {os.getloadavg()[0]:.2f})")
        wall, _, said = run_command(sweep_command(scenario, samples, cluster.address, fmu_dir, folder / "reference"),
                                    folder / "reference")
        print(f"uninterrupted: {wall:.1f} s: {' '.join(said.split()).split(';')[0]}")
        cluster.client.run(take_batches)
        out = folder / "killed"
        sweep = out / f"{scenario.stem}-sweep"
        victim = cluster.processes[1]  # worker0, a direct child (no nanny)
        seen: dict = {}

        def kill_at_half() -> None:
            if "killed" in seen or not (sweep / "sweep.json").exists():
                return
            if "batches" not in seen:
                size = json.loads((sweep / "sweep.json").read_text())["batch_size"]
                seen["batches"] = -(-samples // size)
            parts = len(list(sweep.glob("parts/batch-*.parquet")))
            if parts >= seen["batches"] // 2:
                os.kill(victim.pid, signal.SIGKILL)
                seen.update(killed=parts, at=time.perf_counter())

        began = time.perf_counter()
        wall, _, said = run_command(sweep_command(scenario, samples, cluster.address, fmu_dir, out), out,
                                    watch=kill_at_half)
        victim.wait(timeout=10)
        survivors = list(cluster.client.scheduler_info()["workers"])
        survivor_batches = sum(len(b) for b in cluster.client.run(take_batches).values())
        print(f"killed worker0 (pid {victim.pid}, exit {victim.returncode}) with {seen.get('killed')} of "
              f"{seen.get('batches')} batches on disk, {seen['at'] - began:.1f} s into the command; the sweep "
              f"finished {began + wall - seen['at']:.1f} s later on {len(survivors)} worker "
              f"({', '.join(survivors)}; pid {pids[survivors[0]] if len(survivors) == 1 else '?'}), nothing "
              f"restarted it; the survivor ran {survivor_batches} of the {seen.get('batches')} batches")
        print(f"killed: {wall:.1f} s: {' '.join(said.split()).split(';')[0]}")
        once, holds = every_run_once(sweep / "samples.parquet", samples)
        same = same_rows(sweep / "samples.parquet", folder / "reference" / f"{scenario.stem}-sweep" / "samples.parquet")
        ran = re.search(r"\((\d+) batches run now\)", " ".join(said.split()))
        print(f"samples.parquet: {holds}: every run exactly once: {once}; equal to the uninterrupted run's rows "
              f"(sorted by sample, case), value for value: {same}; batches handled {ran and ran.group(1)}")
        if not (once and same and "killed" in seen and seen["killed"] < seen["batches"] and len(survivors) == 1):
            raise SystemExit("the killed sweep lost or repeated runs, or the kill did not land mid-sweep")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build", help="native FMUs (default: %(default)s)")
    parser.add_argument("--sizes", default="1000,10000,100000",
                        help="samples of each sweep, comma-separated; empty for none (default: %(default)s)")
    parser.add_argument("--loop-steps", type=int, default=2_000_000,
                        help="steps of each reference C loop (default: %(default)s)")
    parser.add_argument("--kill", type=int, default=10_000, metavar="N",
                        help="runs of the kill run; 0 for none (default: %(default)s)")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",") if s]
    with tempfile.TemporaryDirectory(prefix="sweep-cluster-") as tmp:
        tmp = Path(tmp)
        scenario = scenario_file(tmp)
        print(f"{os.cpu_count()} cores; dask scheduler + {WORKERS} dask worker --nthreads 1 --nworkers 1 (nanny); "
              f"tcpa-fmi sweep --scheduler; {scenario.stem}: {STEPS} steps a run, --vary {' --vary '.join(VARY)}")
        if sizes:
            load = os.getloadavg()[0]
            before, before_cpu = two_c_loops(args.fmu_dir, scenario, args.loop_steps)
            print(f"two C loops before: {before / 1e6:.2f} M steps/s wall, {before_cpu / 1e6:.2f} M steps/s of CPU "
                  f"(load average {load:.2f})")
            rows = []
            (tmp / "cluster").mkdir()
            with Cluster(tmp / "cluster") as cluster:
                cluster.client.run(sweep_worker_time.install_timers)
                for n in sizes:
                    rows.append(one_size(cluster, scenario, n, args.fmu_dir, tmp / f"size-{n}"))
                    print(f"  {rows[-1]['said']}")
            load = os.getloadavg()[0]
            after, after_cpu = two_c_loops(args.fmu_dir, scenario, args.loop_steps)
            print(f"two C loops after: {after / 1e6:.2f} M steps/s wall, {after_cpu / 1e6:.2f} M steps/s of CPU "
                  f"(load average {load:.2f})")
            table(rows, (before + after) / 2, STEPS / ((before_cpu + after_cpu) / 2 / WORKERS))
        if args.kill:
            (tmp / "kill").mkdir()
            kill_run(scenario, args.kill, args.fmu_dir, tmp / "kill")
    print(f"\nload average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def table(rows: list[dict], loops: float, one_loop_run: float) -> None:
    """Print the sizes' table and the spreads; ``loops`` [steps/s] of the two C loops, ``one_loop_run`` [s] of
    CPU of a run in one C loop."""
    print(f"\n{'samples':>8} {'load':>5} {'total s':>8} {'sim s':>6} {'CPU/run ms':>10} {'loop %':>6} "
          f"{'proc/run ms':>11} {'client MB':>9} {'workers MB':>11} {'growth MB':>11} {'margin':>6} {'sim':>6} "
          f"{'total':>6}")
    for r in rows:
        margin, sim, total = efficiencies(r, loops, one_loop_run)
        print(f"{r['samples']:>8} {r['load']:>5.2f} {r['total']:>8.2f} {r['simulate']:>6.2f} "
              f"{r['cpu_per_run'] * 1e3:>10.3f} {100 * r['loop_per_run'] / r['cpu_per_run']:>5.1f}% "
              f"{r['process_cpu_per_run'] * 1e3:>11.3f} {r['client_mb']:>9.0f} "
              f"{'/'.join(f'{m:.0f}' for m in r['worker_mb']):>11} "
              f"{'/'.join(f'{m:+.0f}' for m in r['growth_mb']):>11} "
              f"{margin:>5.1f}% {sim:>5.1f}% {total:>5.1f}%")
    print_spreads(rows)

if __name__ == "__main__":
    main()
