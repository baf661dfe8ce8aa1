"""``tcpa-fmi validate --fmu-file`` on ForeignPlant, an FMU tcpa-fmi did not make, against a reference it did not write.

The reference is ForeignPlant's closed form (:mod:`tests.fmus.foreign.closed_form`, partial fractions of G) for a
voltage held piecewise constant, in the FMI Cross-Check layout beside the FMU.  It passes a band of 0.002 of the
range in co-simulation and model exchange (measured errors: 1e-12 and 9e-8 of the range, tests/fmus/
test_foreign_fmu.py), so the 1 % and 30 % scalings below fail only by their scaling.
"""

from __future__ import annotations

import shutil
import zipfile

import numpy as np
import pytest
from junitparser import JUnitXml

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.fmu_check import FmuFileError, MissingBinaryError, validate_fmu_file
from tests.fmus.foreign.build import build_foreign_fmu, fmu_entries, host_platform, write_fmu
from tests.fmus.foreign.closed_form import crossing_time, held_response

SWITCH_TIMES = (0.0, 0.5, 1.5, 3.0)
VOLTAGES = (0.0, 4.0, 7.0, 2.0)
STOP_TIME = 5.0


def write_case(folder, fmu, scale: float = 1.0, name: str | None = None):
    """Copy ``fmu`` into ``folder`` with ``<stem>_ref.csv`` (the closed form times ``scale``), ``_in.csv``, ``_ref.opt``."""
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / (name or fmu.name)
    shutil.copy(fmu, target)
    stem = target.stem
    t = np.round(np.arange(0.0, STOP_TIME + 1e-9, 0.01), 10)
    y = scale * held_response(t, SWITCH_TIMES, VOLTAGES)
    (folder / f"{stem}_ref.csv").write_text('"time","position"\n' + "".join(f"{a!r},{b!r}\n" for a, b in
                                                                             zip(t.tolist(), y.tolist())))
    rows = []
    for k, (start, voltage) in enumerate(zip(SWITCH_TIMES, VOLTAGES)):
        if k:
            rows.append((start, VOLTAGES[k - 1]))
        rows.append((start, voltage))
    rows.append((STOP_TIME, VOLTAGES[-1]))
    (folder / f"{stem}_in.csv").write_text('"time","voltage"\n' + "".join(f"{a!r},{b!r}\n" for a, b in rows))
    (folder / f"{stem}_ref.opt").write_text(f"StartTime, 0.0\nStopTime, {STOP_TIME!r}\nStepSize, 0.001\nRelTol, 1e-08\n")
    return target


def files_under(folder) -> set:
    return {p.relative_to(folder) for p in folder.rglob("*")}


@pytest.mark.parametrize("interface", ("cs", "me"))
@pytest.mark.parametrize("version", (2, 3))
def test_foreign_fmu_passes_against_its_closed_form(foreign_fmus, tmp_path, capsys, version, interface):
    fmu = write_case(tmp_path, foreign_fmus[version])
    code = main(["validate", "--fmu-file", str(fmu), "--interface", interface, "--tolerance", "0.002"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert f"ForeignPlant.fmu ({interface}): 1 signal(s) compared" in out and "0 problem(s)" in out


@pytest.mark.parametrize("version", (2, 3))
def test_a_reference_one_percent_off_fails_a_band_of_0_002(foreign_fmus, tmp_path, capsys, version):
    fmu = write_case(tmp_path, foreign_fmus[version], scale=1.01)
    junit = tmp_path / "report" / "validate.xml"
    code = main(["validate", "--fmu-file", str(fmu), "--tolerance", "0.002", "--junit", str(junit)])
    out = capsys.readouterr().out
    assert code == 1
    assert "problem ForeignPlant.fmu position:" in out and "(first at t = " in out
    xml = JUnitXml.fromfile(str(junit))
    assert xml.tests == 3 and xml.failures == 1 and xml.errors == 0
    cases = {case.name: case for suite in xml for case in suite}
    assert set(cases) == {"modelDescription", "simulation", "position"}
    assert cases["position"].is_failure and cases["modelDescription"].is_passed and cases["simulation"].is_passed


def test_a_reference_thirty_percent_off_fails_the_default_band(foreign_fmus, tmp_path, capsys):
    fmu = write_case(tmp_path, foreign_fmus[2], scale=1.3)
    assert main(["validate", "--fmu-file", str(fmu)]) == 1
    out = capsys.readouterr().out
    assert "problem ForeignPlant.fmu position:" in out and "FMPy's default band" in out
    report = validate_fmu_file(fmu)
    assert [p.signal for p in report.problems] == ["position"]
    assert 0.5 < report.problems[0].time < 5.0


def test_the_default_band_is_wide_enough_for_one_percent(foreign_fmus, tmp_path):
    """FMPy's band (10 % of the range) takes the 1 % that 0.002 refuses: the tighter option is what CI needs."""
    assert validate_fmu_file(write_case(tmp_path, foreign_fmus[3], scale=1.01)).passed


@pytest.mark.parametrize("interface", ("cs", "me"))
def test_an_fmu_that_ends_the_simulation_is_compared_over_the_time_it_ran(tmp_path, interface):
    fmu = build_foreign_fmu(tmp_path / "build", 2, contact_limit=0.4, halt_on_contact=True)
    report = validate_fmu_file(write_case(tmp_path / "case", fmu), interface=interface, tolerance=0.002)
    crossing = crossing_time(0.4, 4.0, start=0.5)  # 4 V from 0.5 s reach 0.4 % before the 7 V step at 1.5 s
    assert crossing < 1.5
    assert report.passed, report.problems
    assert report.ended_at == pytest.approx(crossing, abs=1e-3)
    assert any("ended the simulation at t = " in note and "compared over [0, " in note for note in report.notes)


def altered(tmp_path, fmu, change) -> tuple:
    """A copy of ``fmu`` with its entries changed by ``change(entries)``, in a folder of its own with its case."""
    entries = fmu_entries(fmu)
    change(entries)
    folder = tmp_path / "case"
    target = write_case(folder, fmu)
    write_fmu(target, entries)
    return target, folder


def move_binaries(entries, version, to):
    host = host_platform(version)
    for name in [n for n in entries if n.startswith(f"binaries/{host}/")]:
        entries[name.replace(host, to)] = entries.pop(name)


@pytest.mark.parametrize("version, other", ((2, "win64"), (3, "aarch64-darwin")))
def test_an_fmu_without_this_platforms_binary_exits_2_naming_its_platforms(foreign_fmus, tmp_path, capsys,
                                                                           version, other):
    fmu, folder = altered(tmp_path, foreign_fmus[version], lambda e: move_binaries(e, version, other))
    before = files_under(tmp_path)
    junit = folder / "validate.xml"
    assert main(["validate", "--fmu-file", str(fmu), "--junit", str(junit)]) == 2
    err = capsys.readouterr().err
    assert f"no binary for this platform ({host_platform(version)}" in err
    assert f"the FMU has binaries for: {other}" in err and "Traceback" not in err
    assert files_under(tmp_path) == before
    with pytest.raises(MissingBinaryError):
        validate_fmu_file(fmu)


@pytest.mark.parametrize("entry", ("../escaped.txt", "resources/../../escaped.txt", "/tmp/escaped.txt",
                                   "C:/escaped.txt", "resources\\..\\escaped.txt"))
def test_a_zip_entry_leading_out_of_the_fmu_exits_2_and_writes_nothing(foreign_fmus, tmp_path, capsys, entry):
    def add(entries):
        entries[entry] = b"written where it should not be"

    fmu, folder = altered(tmp_path, foreign_fmus[2], add)
    with zipfile.ZipFile(fmu) as zf:
        assert entry in zf.namelist()  # the archive really holds the hostile name
    before = files_under(tmp_path)
    junit = folder / "validate.xml"
    assert main(["validate", "--fmu-file", str(fmu), "--junit", str(junit)]) == 2
    err = capsys.readouterr().err
    assert f"entry {entry!r} has " in err and "refused" in err and "Traceback" not in err
    assert files_under(tmp_path) == before
    assert not (tmp_path / "escaped.txt").exists() and not (tmp_path.parent / "escaped.txt").exists()


def test_a_malformed_model_description_exits_2_and_writes_nothing(foreign_fmus, tmp_path, capsys):
    def truncate(entries):
        entries["modelDescription.xml"] = entries["modelDescription.xml"][:400]

    fmu, folder = altered(tmp_path, foreign_fmus[3], truncate)
    before = files_under(tmp_path)
    assert main(["validate", "--fmu-file", str(fmu), "--junit", str(folder / "validate.xml")]) == 2
    err = capsys.readouterr().err
    assert "ForeignPlant.fmu: modelDescription.xml is malformed" in err and "Traceback" not in err
    assert files_under(tmp_path) == before


def test_bad_reference_files_exit_2_naming_the_file_and_line(foreign_fmus, tmp_path, capsys):
    fmu = write_case(tmp_path, foreign_fmus[2])
    (tmp_path / "ForeignPlant_ref.opt").write_text("StartTime, 0.0\nStopTime, soon\n")
    assert main(["validate", "--fmu-file", str(fmu)]) == 2
    assert "ForeignPlant_ref.opt: line 2 'StopTime, soon' is not 'Key, number'" in capsys.readouterr().err
    (tmp_path / "ForeignPlant_ref.opt").unlink()
    (tmp_path / "ForeignPlant_in.csv").write_text('"time","volts"\n0,0\n5,0\n')
    with pytest.raises(FmuFileError, match="column 'volts' is not an input of ForeignPlant.fmu \\(closest: voltage\\)"):
        validate_fmu_file(fmu)


def test_an_fmu_that_crashes_fails_without_taking_the_users_files_with_it(tmp_path, capsys):
    fmu = build_foreign_fmu(tmp_path / "build", 2, crash_after=1.0)
    fmu = write_case(tmp_path / "case", fmu)
    junit = tmp_path / "case" / "validate.xml"
    junit.write_text("the report of an earlier run")
    kept = {p: p.read_bytes() for p in (tmp_path / "case").iterdir() if p != junit}
    assert main(["validate", "--fmu-file", str(fmu), "--junit", str(junit)]) == 1  # this process survived
    out = capsys.readouterr().out
    assert "problem ForeignPlant.fmu: simulation failed: the FMU crashed the simulation process" in out
    assert {p: p.read_bytes() for p in kept} == kept
    xml = JUnitXml.fromfile(str(junit))  # replaced whole by the new report
    cases = {case.name: case for suite in xml for case in suite}
    assert cases["simulation"].is_failure and cases["position"].is_failure and cases["modelDescription"].is_passed
