"""FMUs never abort the host process: repeated FMPy hosts in a venv with only fmpy, numpy and scipy.

A pythonfmu FMU whose model code imports SciPy from inside an FMU call aborts about one host in ten at exit
("corrupted double-linked list", fmus/README.md); the FMU runtime imports no SciPy, and this test keeps it so.

Each host process is FMPy's ``simulate_fmu(fmu, stop_time=1)`` (what ``fmpy simulate FMU --stop-time 1``
runs) on every FMU of :data:`FMUS` in turn, then exits: every FMU still runs in ``RUNS[flavor]`` separate
hosts, each with its own exit, in half the process start-ups.  Two hosts run at a time.
"""

from __future__ import annotations

import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

RUNS = {"python": 40, "native": 50}
FMUS = ("TcpaPlant", "PiController")
HOST = "import sys\nfrom fmpy import simulate_fmu\nfor fmu in sys.argv[1:]:\n    simulate_fmu(fmu, stop_time=1)\n"
"""The host: FMPy's simulate_fmu on each FMU named on the command line."""


def _host_runs(bare_python: Path, fmus: list[Path], runs: int) -> list[str]:
    """Run :data:`HOST` on ``fmus`` in ``runs`` processes; return the stderr tails of failed runs."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}

    def host(_) -> str | None:
        done = subprocess.run([str(bare_python), "-I", "-c", HOST, *map(str, fmus)], capture_output=True,
                              text=True, env=env, timeout=120)
        return None if done.returncode == 0 else f"exit {done.returncode}: {done.stderr.strip()[-300:]}"

    with ThreadPoolExecutor(max_workers=2) as pool:
        return [failure for failure in pool.map(host, range(runs)) if failure is not None]


@pytest.mark.parametrize("flavor", ["python", "native"])
def test_repeated_fmpy_hosts_never_abort(bare_python, fmu_dir, native_fmu_dir, flavor):
    folder = fmu_dir if flavor == "python" else native_fmu_dir
    failures = _host_runs(bare_python, [folder / f"{name}.fmu" for name in FMUS], RUNS[flavor])
    assert failures == [], f"{len(failures)} of {RUNS[flavor]} hosts of {', '.join(FMUS)} failed: {failures[:3]}"
