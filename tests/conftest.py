"""Session fixtures: build every FMU of ``fmus/`` once, in both flavors, into a temporary folder.

The suite runs on several pytest-xdist workers (``-n auto`` in pyproject.toml); what a fixture makes
(the FMU builds, a bare venv) is made once for all workers, under a file lock in the run's base
temporary folder, and reused by the others.  :func:`pytest_collection_modifyitems` orders the test files
so that the others have work while one worker builds the FMUs.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Callable

import pytest
from filelock import FileLock

from tcpa_fmi.fmu.build import flavor_dir

REPO = Path(__file__).resolve().parents[1]


def shared_folder(tmp_path_factory, name: str, make: Callable[[Path], None]) -> Path:
    """``name`` under the run's base temporary folder, made by ``make`` once for every xdist worker."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the workers' base folders share this parent
    target = root / name
    with FileLock(str(target) + ".lock"):
        if not (target / ".complete").is_file():
            shutil.rmtree(target, ignore_errors=True)
            target.mkdir(parents=True)
            make(target)
            (target / ".complete").touch()
    return target


def pytest_collection_modifyitems(config, items) -> None:
    """Order the test files (xdist hands them out in this order: ``--no-loadscope-reorder`` in pyproject.toml).

    A fresh install spends minutes of one core in zig's first build of the mingw-w64 C runtime, which every
    Windows binary waits on: the shared FMU build (:func:`fmu_build`) and the tests marked
    ``cross_compiles``.  So the first file is one that needs :func:`fmu_build` (its worker starts the build
    at once), then come the files that need neither (the other workers run them meanwhile), then the rest;
    within each group the files with more tests first, as xdist orders them by default.
    """
    files: dict[str, list] = {}
    for item in items:
        files.setdefault(item.nodeid.split("::")[0], []).append(item)

    def waits_on_windows(file_items) -> bool:
        return any("fmu_build" in item.fixturenames or item.get_closest_marker("cross_compiles")
                   for item in file_items)

    by_size = sorted(files.values(), key=len, reverse=True)  # stable: collection order among equals
    late = [f for f in by_size if waits_on_windows(f)]
    early = [f for f in by_size if not waits_on_windows(f)]
    first = [f for f in late if any("fmu_build" in item.fixturenames for item in f)][:1]
    items[:] = [item for f in first + early + [f for f in late if f not in first] for item in f]


def _build_both_flavors(out: Path) -> None:
    """What the quickstart's main job, ``tcpa-fmi reproduce``, builds first (its build step itself)."""
    from tcpa_fmi.orchestration.builds import build_all

    build_all(out)


@pytest.fixture(scope="session")
def fmu_build(tmp_path_factory) -> Path:
    """A build folder laid out as ``tcpa-fmi build`` lays out ``fmus/build``: native FMUs in it, pythonfmu
    ones in its ``python/``, every FMU source of ``fmus/`` built from this tree by the build step of
    ``tcpa-fmi reproduce``.  Shared by every test: read it, never write into it."""
    return shared_folder(tmp_path_factory, "build", _build_both_flavors)


@pytest.fixture(scope="session")
def fmu_dir(fmu_build) -> Path:
    """Folder holding the pythonfmu flavor ``<Name>.fmu`` of every FMU."""
    return flavor_dir(fmu_build, "python")


@pytest.fixture(scope="session")
def native_fmu_dir(fmu_build) -> Path:
    """Folder holding the native flavor ``<Name>.fmu`` of every FMU."""
    return flavor_dir(fmu_build, "native")


BARE_PACKAGES = ("fmpy", "numpy", "scipy")
"""What the bare venv holds: the FMU importer and its numerical dependencies."""


def pinned(packages) -> list[str]:
    """``name==version`` of each package as installed in the running test environment."""
    return [f"{name}=={metadata.version(name)}" for name in packages]


@pytest.fixture(scope="session")
def bare_python(tmp_path_factory) -> Path:
    """Python of a fresh venv holding only fmpy, numpy and scipy (no tcpa-fmi, no pythonfmu), at the versions
    of the running test environment, so that the result does not depend on the day the venv is made."""

    def make(venv: Path) -> None:
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(venv / "bin" / "pip"), "install", "-q", *pinned(BARE_PACKAGES)], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    return shared_folder(tmp_path_factory, "bare_venv", make) / "bin" / "python"


@pytest.fixture(scope="session")
def foreign_fmus(tmp_path_factory) -> dict[int, Path]:
    """ForeignPlant (``tests/fmus/foreign``, an FMU not made by tcpa-fmi) for this machine, by FMI version:
    ``{2: .../fmi2/ForeignPlant.fmu, 3: .../fmi3/ForeignPlant.fmu}``.  Shared: read them, never write into them."""
    from tests.fmus.foreign.build import build_foreign_fmu

    def make(out: Path) -> None:
        for version in (2, 3):
            build_foreign_fmu(out / f"fmi{version}", version)

    folder = shared_folder(tmp_path_factory, "foreign_fmus", make)
    return {version: folder / f"fmi{version}" / "ForeignPlant.fmu" for version in (2, 3)}
