"""The same sources build the same bytes: native FMUs (FMI 2.0 and 3.0) are reproducible.

Two native FMUs and one pythonfmu FMU are rebuilt in this test (a full build takes minutes) and compared
byte for byte with the session's build of every FMU, made earlier, in another
temporary folder; every binary of the session build is checked for the
temporary build folder's name, and the Mach-O ones for their install name.
"""

from __future__ import annotations

import filecmp
import uuid
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from tcpa_fmi.fmu import reproducible
from tcpa_fmi.fmu.build import build_fmu, build_native, fmu_sources
from tcpa_fmi.fmu.native_build import FMI3_PLATFORMS, PLATFORMS
from tests.conftest import REPO, shared_folder
from tests.fmus.test_native_fmi3 import _build_fmi3

REBUILT = ["TcpaPlant", "PiController"]
"""FMUs built a second time: a continuous plant (the LTI block) and a discrete controller."""
NATIVE = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]


def _build(out: Path, names, fmi_version: int) -> None:
    for name in names:
        build_native(REPO / "fmus" / name, out, fmi_version=fmi_version)


@pytest.fixture(scope="module")
def fmi3_build(tmp_path_factory) -> Path:
    """Every native FMU as FMI 3.0 (all platforms): the build test_native_fmi3.py makes, made once per run."""
    return shared_folder(tmp_path_factory, "native_fmi3", _build_fmi3)


@pytest.fixture(scope="module")
def builds(native_fmu_dir, fmi3_build) -> dict[int, Path]:
    return {2: native_fmu_dir, 3: fmi3_build}


@pytest.mark.parametrize("fmi_version", [2, 3], ids=["fmi2", "fmi3"])
def test_native_fmus_rebuilt_from_the_same_sources_are_byte_identical(builds, tmp_path, monkeypatch, fmi_version):
    monkeypatch.delenv(reproducible.SOURCE_DATE_EPOCH, raising=False)
    _build(tmp_path, REBUILT, fmi_version)
    for name in REBUILT:
        first, second = builds[fmi_version] / f"{name}.fmu", tmp_path / f"{name}.fmu"
        assert filecmp.cmp(first, second, shallow=False), f"{name} (FMI {fmi_version}.0): {_differences(first, second)}"


def test_pythonfmu_flavor_rebuilt_is_byte_identical_with_a_guid_from_its_content(fmu_dir, tmp_path, monkeypatch):
    monkeypatch.delenv(reproducible.SOURCE_DATE_EPOCH, raising=False)
    rebuilt = build_fmu(REPO / "fmus" / "TcpaPlant", tmp_path)
    assert filecmp.cmp(fmu_dir / "TcpaPlant.fmu", rebuilt, shallow=False), _differences(fmu_dir / "TcpaPlant.fmu",
                                                                                        rebuilt)
    md = read_model_description(str(rebuilt))
    assert md.generationDateAndTime is None
    other = read_model_description(str(fmu_dir / "PiController.fmu"))
    assert md.guid != other.guid and uuid.UUID(md.guid).version == 5  # not pythonfmu's uuid1()


def _differences(first: Path, second: Path) -> list[str]:
    """The entries whose content or zip metadata differ (for the failure message)."""
    with zipfile.ZipFile(first) as a, zipfile.ZipFile(second) as b:
        names = sorted(set(a.namelist()) | set(b.namelist()))
        return [n for n in names if n not in a.namelist() or n not in b.namelist() or a.read(n) != b.read(n)
                or a.getinfo(n).date_time != b.getinfo(n).date_time] or ["zip metadata"]


@pytest.mark.parametrize("fmi_version", [2, 3], ids=["fmi2", "fmi3"])
def test_no_native_binary_holds_a_build_path_and_mach_o_install_names_are_rpath(builds, fmi_version):
    platforms = PLATFORMS if fmi_version == 2 else FMI3_PLATFORMS
    for name in NATIVE:
        with zipfile.ZipFile(builds[fmi_version] / f"{name}.fmu") as zf:
            for platform in platforms:
                binary = zf.read(f"binaries/{platform.folder}/{name}{platform.suffix}")
                assert b"tcpa_fmi_native_" not in binary, (name, platform.folder)
                assert b"/tmp/" not in binary and str(REPO).encode() not in binary, (name, platform.folder)
                if platform.suffix == ".dylib":
                    assert f"@rpath/{name}.dylib\0".encode() in binary, (name, platform.folder)


def test_fmu_entries_are_sorted_with_fixed_dates_and_modes(native_fmu_dir):
    with zipfile.ZipFile(native_fmu_dir / "TcpaPlant.fmu") as zf:
        infos = zf.infolist()
    assert [i.filename for i in infos] == sorted(i.filename for i in infos)
    assert {i.date_time for i in infos} == {reproducible.ZIP_DATE_TIME}
    assert {i.external_attr >> 16 for i in infos} == {reproducible.FILE_MODE}
    assert {i.compress_type for i in infos} == {zipfile.ZIP_DEFLATED}


def test_generation_date_is_left_out_without_source_date_epoch(native_fmu_dir, fmi3_build):
    for folder in (native_fmu_dir, fmi3_build):
        assert read_model_description(str(folder / "Reference.fmu")).generationDateAndTime is None


def test_source_date_epoch_sets_the_generation_date_and_the_zip_dates(monkeypatch, tmp_path):
    monkeypatch.setenv(reproducible.SOURCE_DATE_EPOCH, "1700000000")
    assert reproducible.generation_date() == "2023-11-14T22:13:20Z"
    reproducible.write_zip({"b.txt": b"b", "a/x.txt": b"x"}, tmp_path / "t.zip")
    with zipfile.ZipFile(tmp_path / "t.zip") as zf:
        assert [i.filename for i in zf.infolist()] == ["a/x.txt", "b.txt"]
        assert {i.date_time for i in zf.infolist()} == {(2023, 11, 14, 22, 13, 20)}
    monkeypatch.setenv(reproducible.SOURCE_DATE_EPOCH, "0")
    assert reproducible.zip_date_time() == reproducible.ZIP_DATE_TIME  # zip cannot hold dates before 1980


@pytest.mark.parametrize("value", ["yesterday", "-5", "1.5"])
def test_a_malformed_source_date_epoch_is_refused_naming_the_variable(monkeypatch, value):
    monkeypatch.setenv(reproducible.SOURCE_DATE_EPOCH, value)
    with pytest.raises(reproducible.SourceDateEpochError, match=f"SOURCE_DATE_EPOCH = '{value}'"):
        reproducible.generation_date()
