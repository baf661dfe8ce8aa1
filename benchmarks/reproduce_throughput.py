"""Wall and CPU time of ``tcpa-fmi reproduce --no-build`` beside another checkout's, one after the other.

The command runs as its users run it, ``python -m tcpa_fmi reproduce
--no-build`` in a subprocess, once for each tree in the order this tree,
the baseline, the baseline, this tree (``--pairs`` times), so that a change
of the machine's load between runs falls on both. Each run writes into its
own temporary folder; the wall time is measured around the subprocess, the
CPU time (user + sys, its worker processes included) from
:func:`resource.getrusage` of the children. The script prints every run,
the ratio of the sums, each tree's phase table of its last run, and
whether both reproduced every thesis claim.

Run:  python benchmarks/reproduce_throughput.py --baseline DIR [--baseline-fmu-dir DIR/fmus/build] [--pairs 1]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass
class Run:
    tree: str
    wall: float
    cpu: float
    output: str

    @property
    def claims(self) -> str:
        return next((line for line in self.output.splitlines() if "thesis claims reproduced" in line), "no claims line")


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def reproduce(python: str, code: Path, fmu_dir: Path, out: Path, tree: str) -> Run:
    """One ``python -m tcpa_fmi reproduce --no-build`` with the code of checkout ``code`` (in its own
    environment, :mod:`checkouts`; ``python`` is ignored for a checkout that is installed into one)."""
    from checkouts import cli, one_package

    command, env = cli(code)
    if not one_package(code):
        command[0] = python
    args = [*command, "reproduce", "--no-build", "--fmu-dir", str(fmu_dir), "--out", str(out)]
    env = {**env, "COLUMNS": "100"}
    cpu = _children_cpu()
    began = time.perf_counter()
    done = subprocess.run(args, cwd=code, env=env, check=True, capture_output=True, text=True)
    return Run(tree, time.perf_counter() - began, _children_cpu() - cpu, done.stdout)


def phase_table(output: str) -> str:
    """The "where the time went" table the command printed."""
    lines = output.splitlines()
    start = next((i for i, line in enumerate(lines) if "where the time went" in line), len(lines))
    return "\n".join(lines[start:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", type=Path, required=True, metavar="DIR", help="the other checkout")
    parser.add_argument("--baseline-fmu-dir", type=Path, help="FMUs of DIR (default: DIR/fmus/build)")
    parser.add_argument("--baseline-python", default=sys.executable,
                        help="Python that runs DIR's code (default: this one)")
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build",
                        help="this tree's FMUs (default: %(default)s)")
    parser.add_argument("--pairs", type=int, default=1,
                        help="times to run this tree, DIR, DIR, this tree (default: %(default)s)")
    args = parser.parse_args()
    baseline_fmus = args.baseline_fmu_dir or args.baseline / "fmus" / "build"
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    runs: list[Run] = []
    with tempfile.TemporaryDirectory(prefix="reproduce-throughput-") as tmp:
        for i in range(args.pairs):
            for j, tree in enumerate(("this tree", "baseline", "baseline", "this tree")):
                out = Path(tmp) / f"{i}-{j}"
                if tree == "baseline":
                    run = reproduce(args.baseline_python, args.baseline, baseline_fmus, out, tree)
                else:
                    run = reproduce(sys.executable, REPO, args.fmu_dir, out, tree)
                runs.append(run)
                print(f"  {tree:<10} {run.wall:7.2f} s wall {run.cpu:7.2f} s CPU   {run.claims}")
    mine = [r for r in runs if r.tree == "this tree"]
    baseline = [r for r in runs if r.tree == "baseline"]
    for label, chosen in (("baseline", baseline), ("this tree", mine)):
        print(f"\n{label}, last run:\n{phase_table(chosen[-1].output)}")
    wall = sum(r.wall for r in mine) / sum(r.wall for r in baseline)
    cpu = sum(r.cpu for r in mine) / sum(r.cpu for r in baseline)
    each = ", ".join(f"{m.wall / t.wall:.3f}" for m, t in zip(mine, baseline))
    print(f"\nthis tree / baseline ({args.baseline}): wall {wall:.3f} (run by run {each}), CPU {cpu:.3f}")


if __name__ == "__main__":
    main()
