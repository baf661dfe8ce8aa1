"""Session fixtures: build every FMU of ``fmus/`` once into a temporary folder."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tcpa_fmi.fmu.build import build_fmu, build_native, fmu_sources

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Folder holding ``<Name>.fmu`` for every FMU source in ``fmus/``, built from this tree."""
    out = tmp_path_factory.mktemp("fmus")
    for source in fmu_sources(REPO / "fmus"):
        build_fmu(source, out)
    return out


@pytest.fixture(scope="session")
def native_fmu_dir(tmp_path_factory) -> Path:
    """Folder holding the native flavor ``<Name>.fmu`` of every FMU source with a ``model.c``."""
    out = tmp_path_factory.mktemp("native")
    for source in fmu_sources(REPO / "fmus"):
        if (source / "model.c").is_file():
            build_native(source, out)
    return out


@pytest.fixture(scope="session")
def bare_python(tmp_path_factory) -> Path:
    """Python of a fresh venv holding only fmpy, numpy and scipy (no tcpa-fmi, no pythonfmu)."""
    venv = tmp_path_factory.mktemp("bare_venv")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "fmpy", "numpy", "scipy"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return venv / "bin" / "python"
