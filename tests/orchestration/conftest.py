"""Fixtures of the design tests: the native FMUs they co-simulate, built once per session for this platform only."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import REPO, shared_folder

DESIGN_FMUS = ("PiController", "DobPiController", "ImcController", "Pid2Dof", "Reference", "TcpaPlant",
               "TcpaLabPlant", "TcpaForce", "AntagonisticMechanics")


def _build(out: Path) -> None:
    import platform

    from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
    from tcpa_fmi.fmu.native_build import PLATFORMS, build_native_fmu

    system = {"Linux": "linux64", "Windows": "win64", "Darwin": "darwin64"}[platform.system()]
    host = tuple(p for p in PLATFORMS if p.folder == system)
    for name in DESIGN_FMUS:
        source = REPO / "fmus" / name
        slave = load_slave_class(source)
        build_native_fmu(source, out, slave, resolve_parameters(slave), platforms=host)


@pytest.fixture(scope="session")
def design_fmus(tmp_path_factory) -> Path:
    """Folder with the native FMUs of :data:`DESIGN_FMUS` (host platform binaries only)."""
    return shared_folder(tmp_path_factory, "design_fmus", _build)
