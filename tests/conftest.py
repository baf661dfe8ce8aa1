"""Session fixtures: build every FMU of ``fmus/`` once, in both flavors, into a temporary folder."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tcpa_fmi.fmu.build import build_fmu, build_native, flavor_dir, fmu_sources

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def fmu_build(tmp_path_factory) -> Path:
    """A build folder laid out as ``tcpa-fmi build`` lays out ``fmus/build``: native FMUs in it, pythonfmu
    ones in its ``python/``, every FMU source of ``fmus/`` built from this tree."""
    out = tmp_path_factory.mktemp("build")
    for source in fmu_sources(REPO / "fmus"):
        build_fmu(source, flavor_dir(out, "python"))
        build_native(source, flavor_dir(out, "native"))
    return out


@pytest.fixture(scope="session")
def fmu_dir(fmu_build) -> Path:
    """Folder holding the pythonfmu flavor ``<Name>.fmu`` of every FMU."""
    return flavor_dir(fmu_build, "python")


@pytest.fixture(scope="session")
def native_fmu_dir(fmu_build) -> Path:
    """Folder holding the native flavor ``<Name>.fmu`` of every FMU."""
    return flavor_dir(fmu_build, "native")


@pytest.fixture(scope="session")
def bare_python(tmp_path_factory) -> Path:
    """Python of a fresh venv holding only fmpy, numpy and scipy (no tcpa-fmi, no pythonfmu)."""
    venv = tmp_path_factory.mktemp("bare_venv")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "fmpy", "numpy", "scipy"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return venv / "bin" / "python"
