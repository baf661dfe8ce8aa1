"""tcpa_fmi.locations: a checkout keeps fmus/build; an install uses the user cache keyed by version and sources."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import tcpa_fmi
from tcpa_fmi import locations

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def installed(monkeypatch, tmp_path):
    """As in an installed wheel: no checkout, the FMU sources a copy in ``tmp_path/sources``, the cache in tmp."""
    sources = tmp_path / "sources"
    shutil.copytree(REPO / "fmus", sources, ignore=shutil.ignore_patterns("build", "__pycache__"))
    monkeypatch.setattr(locations, "checkout_root", lambda: None)
    monkeypatch.setattr(locations, "fmu_sources_dir", lambda: sources)
    monkeypatch.setattr(locations, "user_cache", lambda: tmp_path / "cache")
    monkeypatch.delenv(locations.FMU_DIR_VARIABLE, raising=False)
    return sources


def test_a_checkout_keeps_its_layout(monkeypatch):
    monkeypatch.delenv(locations.FMU_DIR_VARIABLE, raising=False)
    assert locations.checkout_root() == REPO
    assert locations.fmu_sources_dir() == REPO / "fmus"
    assert locations.default_fmu_dir() == REPO / "fmus" / "build"
    assert locations.loop_cache_dirs("native_loop", REPO / "x") == [REPO / "x", locations.user_cache() / "native_loop"]


def test_the_environment_variable_names_the_fmu_folder(monkeypatch, tmp_path):
    monkeypatch.setenv(locations.FMU_DIR_VARIABLE, str(tmp_path))
    assert locations.default_fmu_dir() == tmp_path


def test_an_install_builds_into_the_user_cache_keyed_by_version_and_sources(installed, tmp_path):
    folder = locations.default_fmu_dir()
    assert folder == tmp_path / "cache" / "fmus" / f"{tcpa_fmi.__version__}-{locations.sources_hash()}"
    assert locations.loop_cache_dirs("export_fmu", REPO / "x") == [tmp_path / "cache" / "export_fmu"]


def test_the_sources_hash_follows_every_source_but_not_the_builds(installed):
    before = locations.sources_hash()
    (installed / "build").mkdir()
    (installed / "build" / "TcpaPlant.fmu").write_bytes(b"built")
    assert locations.sources_hash() == before
    model = installed / "TcpaPlant" / "model.c"
    model.write_text(model.read_text() + "\n/* edited */\n")
    assert locations.sources_hash() != before
    model.write_text(model.read_text().replace("\n/* edited */\n", ""))
    assert locations.sources_hash() == before
    runtime = installed / "runtime" / "runtime.h"
    runtime.write_text(runtime.read_text() + " ")
    assert locations.sources_hash() != before
