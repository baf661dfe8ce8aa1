"""FMUs never abort the host process: repeated ``fmpy simulate`` runs in a venv with only fmpy, numpy and scipy.

The pythonfmu flavor used to abort about one host in ten at exit ("corrupted double-linked list") when its
model code imported SciPy from inside an FMU call (fmus/README.md); the FMU runtime no longer imports SciPy.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

RUNS = {"python": 40, "native": 50}


def _fmpy_runs(bare_python: Path, fmu: Path, runs: int) -> list[str]:
    """Run ``fmpy simulate FMU --stop-time 1`` ``runs`` times; return the stderr tails of failed runs."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    failures = []
    for _ in range(runs):
        done = subprocess.run([str(bare_python), "-I", "-m", "fmpy", "simulate", str(fmu),
                               "--stop-time", "1"], capture_output=True, text=True, env=env, timeout=120)
        if done.returncode != 0:
            failures.append(f"exit {done.returncode}: {done.stderr.strip()[-300:]}")
    return failures


@pytest.mark.parametrize("name", ["TcpaPlant", "PiController"])
@pytest.mark.parametrize("flavor", ["python", "native"])
def test_repeated_fmpy_simulate_runs_never_abort(bare_python, fmu_dir, native_fmu_dir, flavor, name):
    folder = fmu_dir if flavor == "python" else native_fmu_dir
    failures = _fmpy_runs(bare_python, folder / f"{name}.fmu", RUNS[flavor])
    assert failures == [], f"{len(failures)} of {RUNS[flavor]} runs failed: {failures[:3]}"
