"""Soak: run ``fmpy simulate FMU --stop-time 1`` many times for every FMU and count the runs that fail.

The record behind fmus/README.md's "aborts at host exit" entry.  Each run is a new host process of a
Python that has only fmpy, numpy and scipy (``--python``; default: a venv made here), so nothing of
tcpa-fmi is importable outside the FMU.

    python benchmarks/soak_fmus.py --fmu-dir fmus/build --runs 200 [--python /path/to/bare/python]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


def bare_python(folder: Path) -> Path:
    """A venv in ``folder`` with only fmpy, numpy and scipy."""
    subprocess.run([sys.executable, "-m", "venv", str(folder)], check=True)
    subprocess.run([str(folder / "bin" / "pip"), "install", "-q", "fmpy", "numpy", "scipy"], check=True)
    return folder / "bin" / "python"


def run_once(python: Path, fmu: Path) -> str | None:
    """One ``fmpy simulate`` run; the failure (exit code and last stderr line) or None."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    done = subprocess.run([str(python), "-I", "-m", "fmpy", "simulate", str(fmu), "--stop-time", "1"],
                          capture_output=True, text=True, env=env, timeout=300)
    if done.returncode == 0:
        return None
    tail = done.stderr.strip().splitlines()[-1:] or [""]
    return f"exit {done.returncode}: {tail[0][:200]}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=Path("fmus/build"),
                        help="build folder: native FMUs in it, pythonfmu ones in its python/ (default: %(default)s)")
    parser.add_argument("--runs", type=int, default=200, help="runs per FMU and flavor (default: %(default)s)")
    parser.add_argument("--python", type=Path, help="a Python with only fmpy, numpy and scipy (default: make one)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs in parallel")
    parser.add_argument("--flavor", choices=["native", "python", "all"], default="all")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        python = args.python or bare_python(Path(tmp) / "bare")
        flavors = {"native": args.fmu_dir, "python": args.fmu_dir / "python"}
        if args.flavor != "all":
            flavors = {args.flavor: flavors[args.flavor]}
        print(f"{'flavor':8} {'FMU':24} {'runs':>5} {'failed':>6}  seconds  first failure")
        total_failed = 0
        for flavor, folder in flavors.items():
            for fmu in sorted(folder.glob("*.fmu")):
                start = time.perf_counter()
                with ThreadPoolExecutor(args.jobs) as pool:
                    failures = [f for f in pool.map(lambda _: run_once(python, fmu), range(args.runs)) if f]
                total_failed += len(failures)
                print(f"{flavor:8} {fmu.stem:24} {args.runs:5d} {len(failures):6d}  {time.perf_counter() - start:7.1f}"
                      f"  {failures[0] if failures else ''}", flush=True)
        print(f"total failed runs: {total_failed}")
    return 1 if total_failed else 0


if __name__ == "__main__":
    sys.exit(main())
