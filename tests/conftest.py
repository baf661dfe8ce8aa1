"""Session fixtures: build every FMU of ``fmus/`` once into a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest
import scipy.signal  # noqa: F401  -- import SciPy before any FMU loads it (see orchestration/master.py)

from tcpa_fmi.fmu.build import build_fmu, fmu_sources

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Folder holding ``<Name>.fmu`` for every FMU source in ``fmus/``, built from this tree."""
    out = tmp_path_factory.mktemp("fmus")
    for source in fmu_sources(REPO / "fmus"):
        build_fmu(source, out)
    return out
