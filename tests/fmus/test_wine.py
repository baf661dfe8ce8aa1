"""The Windows binaries of every native FMU run, under wine, and equal the Linux binaries bit for bit.

``c_importer/importer.c`` is compiled twice with the zig cc of the native build: for x86_64-linux-gnu and
for x86_64-windows-gnu.  The Windows build runs under wine64 (Debian's ``wine64`` package; ``.ci/run``
installs it) against every FMU's ``win64`` (FMI 2.0) and ``x86_64-windows`` (FMI 3.0) DLL, all of them in
one wine process (``importer @JOBS``: wine starts once), the Linux build against the ``linux64`` /
``x86_64-linux`` binaries; each replays the FMU's Cross-Check case and writes every output at every
communication point as its 64 bits.  The two traces must be identical, except where a model calls a
transcendental function of the C library on the replayed path (:data:`LIBM_DEPENDENT`): glibc's sin, cos
and log (the Linux binaries) and zig's compiler-rt ones linked into the DLLs are not correctly rounded and
differ in the last bit now and then, so those FMUs agree to 1e-9 of each signal's range (the native vs
Python tolerance) instead.  The loop FMU of ``tcpa-fmi export-fmu`` (its C master and the component models
compiled into one library) runs the same way: its win64 DLL under wine against its linux64 library.  The macOS
binaries are only inspected (test_native_fmi3.py, test_reproducible_build.py): nothing here can run them.

Where ``.ci/run`` can install wine64 it sets ``TCPA_FMI_REQUIRE_WINE=1``: a missing wine then fails these tests
instead of skipping them.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path, PureWindowsPath

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from tcpa_fmi.fmu.build import fmu_sources
from tcpa_fmi.fmu.native_build import CFLAGS, fmi2_headers_dir, run_zig
from tests.conftest import REPO
from tests.fmus.test_reproducible_build import fmi3_build  # noqa: F401  (the FMI 3.0 build fixture)

NATIVE = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]
IMPORTER_SOURCE = Path(__file__).parent / "c_importer" / "importer.c"
TS = 0.001
"""Communication step of the replay [s] (as in test_c_importer.py)."""
BINARY = {2: {"linux": ("linux64", ".so"), "windows": ("win64", ".dll")},
          3: {"linux": ("x86_64-linux", ".so"), "windows": ("x86_64-windows", ".dll")}}
"""FMI version -> system -> (binaries/ folder, library suffix)."""
LIBM_DEPENDENT = {
    "ArmDynamics": "sin(theta) of the gravity torque",
    "TcpaLabPlant": "log and cos of the sensor-noise generator (Box-Muller)",
}
"""FMUs whose replay calls a C library transcendental function; every other FMU must match bit for bit."""
REL_TOL = 1e-9
"""Agreement of the LIBM_DEPENDENT FMUs, relative to each signal's range."""

pytestmark = pytest.mark.skipif(not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")),
                                reason="compares the Windows binaries under wine with the x86_64 Linux binaries")


def _wine_executable() -> str | None:
    """wine64 of Debian's wine64 package (``wine`` on PATH, or the loader itself)."""
    for candidate in ("wine64", "wine", "/usr/lib/wine/wine64"):
        found = shutil.which(candidate)
        if found:
            return found
    return None


@pytest.fixture(scope="module")
def wine(tmp_path_factory):
    """(command, environment) of a wine64 with its own prefix in this run's temporary folder; the wineserver
    is stopped afterwards."""
    executable = _wine_executable()
    if executable is None and os.environ.get("TCPA_FMI_REQUIRE_WINE") == "1":
        pytest.fail("wine64 is not installed, and TCPA_FMI_REQUIRE_WINE=1 (set by .ci/run where apt-get can install "
                    "it) says it must be: apt-get install wine64")
    if executable is None:
        pytest.skip("wine64 is not installed (Debian: apt-get install wine64; .ci/run installs it where it runs "
                    "as root with apt-get)")
    env = {**os.environ, "WINEPREFIX": str(tmp_path_factory.mktemp("wineprefix")), "WINEDEBUG": "-all",
           "WINEDLLOVERRIDES": "mscoree,mshtml="}  # no Mono or Gecko installer dialogs at the first start
    yield executable, env
    wineserver = shutil.which("wineserver") or "/usr/lib/wine/wineserver64"
    if Path(wineserver).exists():
        subprocess.run([wineserver, "-k"], env=env, capture_output=True, timeout=60)


EXECUTABLE_FLAGS = [f for f in CFLAGS if f not in ("-shared", "-fPIC", "-fvisibility=hidden")]
"""The native FMUs' flags for an executable; ``-s`` on Windows as theirs: with the same flags zig reuses the
mingw-w64 C runtime it built for the DLLs (minutes of compiling), other flags make it build another."""


def _compile(target: str, out: Path, *libraries: str) -> Path:
    result = run_zig(["cc", "-target", target, *EXECUTABLE_FLAGS, "-Wextra", "-Werror", "-I", str(fmi2_headers_dir()),
                      "-o", str(out), str(IMPORTER_SOURCE), *libraries])
    assert result.returncode == 0, result.stderr
    return out


@pytest.fixture(scope="module")
def importers(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("importers")
    return {"linux": _compile("x86_64-linux-gnu", folder / "importer", "-ldl", "-lm"),
            "windows": _compile("x86_64-windows-gnu", folder / "importer.exe", "-s")}


def _windows_path(path: Path) -> str:
    """The path as a Windows program under wine sees it (drive Z: is the root of the Unix file system)."""
    return str(PureWindowsPath("Z:\\", *Path(path).resolve().parts[1:]))


def _job(fmu: Path, name: str, fmi_version: int, system: str, out: Path) -> tuple[list[str], Path]:
    """The importer's arguments replaying ``name``'s reference case on one of its binaries, and its trace."""
    unzipdir = out / f"fmi{fmi_version}" / name
    if not unzipdir.is_dir():
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(unzipdir)
    md = read_model_description(str(unzipdir / "modelDescription.xml"))
    folder, suffix = BINARY[fmi_version][system]
    source = REPO / "fmus" / name
    ref = read_csv(str(source / f"{name}_ref.csv"))
    inputs_csv = source / f"{name}_in.csv"
    inputs = list(read_csv(str(inputs_csv)).dtype.names[1:]) if inputs_csv.is_file() else []
    variables = {v.name: v for v in md.modelVariables}
    trace = out / f"{name}.fmi{fmi_version}.{system}.trace"
    path = _windows_path if system == "windows" else str
    if fmi_version == 2:
        token, resources = md.guid, "file:///" + path(unzipdir / "resources").replace("\\", "/").lstrip("/")
    else:
        token, resources = md.instantiationToken, path(unzipdir / "resources") + ("\\" if system == "windows" else "/")
    args = [path(unzipdir / "binaries" / folder / f"{md.coSimulation.modelIdentifier}{suffix}"), token, resources,
            path(inputs_csv) if inputs else "-", path(source / f"{name}_ref.opt")]
    args += [f"in:{n}={variables[n].valueReference}" for n in inputs]
    args += [f"out:{n}={variables[n].valueReference}" for n in ref.dtype.names[1:]]
    args += [f"step:{TS!r}", f"fmi:{fmi_version}", f"trace:{path(trace)}"]
    return args, trace


def _run_jobs(command: list[str], jobs: list[list[str]], jobs_file: Path, env=None) -> list[str]:
    """Run the importer once over every job; the outputs of each job."""
    jobs_file.write_text("".join("\t".join(job) + "\n" for job in jobs), encoding="utf-8")
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=900)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    text = result.stdout.replace("\r\n", "\n")
    parts = text.split("== ")[1:]
    assert [p.split("\n", 1)[0] for p in parts] == [str(i + 1) for i in range(len(jobs))], text[-2000:]
    return [p.split("\n", 1)[1] for p in parts]


def test_windows_binaries_under_wine_equal_the_linux_binaries_bit_for_bit(wine, importers, native_fmu_dir,
                                                                          fmi3_build, tmp_path):
    cases = [(name, version) for version in (2, 3) for name in NATIVE]
    builds = {2: native_fmu_dir, 3: fmi3_build}
    jobs = {system: [_job(builds[v] / f"{name}.fmu", name, v, system, tmp_path) for name, v in cases]
            for system in ("linux", "windows")}
    linux = _run_jobs([str(importers["linux"]), f"@{tmp_path / 'linux.jobs'}"], [a for a, _ in jobs["linux"]],
                      tmp_path / "linux.jobs")
    executable, env = wine
    windows = _run_jobs([executable, str(importers["windows"]), "@" + _windows_path(tmp_path / "windows.jobs")],
                        [a for a, _ in jobs["windows"]], tmp_path / "windows.jobs", env=env)
    for i, (name, version) in enumerate(cases):
        linux_trace = _values(jobs["linux"][i][1])
        windows_trace = _values(jobs["windows"][i][1])
        assert linux_trace.shape[0] > 1000 and np.ptp(linux_trace, axis=0).max() > 0, (name, version)  # it moved
        assert windows_trace.shape == linux_trace.shape, (name, version)
        if name in LIBM_DEPENDENT:
            scale = np.maximum(np.ptp(linux_trace, axis=0), 1e-12)
            deviation = np.max(np.abs(windows_trace - linux_trace) / scale)
            assert deviation <= REL_TOL, f"{name} FMI {version}.0 ({LIBM_DEPENDENT[name]}): {deviation:.3g} of range"
        else:
            assert windows[i] == linux[i], f"{name} FMI {version}.0: final outputs differ"
            assert np.array_equal(windows_trace.view(np.uint64), linux_trace.view(np.uint64)), \
                f"{name} FMI {version}.0: traces differ"


def _values(trace: Path) -> np.ndarray:
    """The trace's values (one row per communication point), from their 64 bits."""
    rows = [[int(word, 16) for word in line.split()] for line in trace.read_text(encoding="utf-8").splitlines()]
    return np.array(rows, dtype=np.uint64).view(np.float64)


LOOP_CASE = ("ch3_2_step", "controller-PI-AW_amplitude-4", 20.0)
"""The exported case (scenario, case, stop time [s]): a saturating PI-AW loop whose models call only sqrt."""


def test_loop_fmu_win64_dll_under_wine_equals_its_linux64_library_bit_for_bit(wine, importers, fmu_build, tmp_path):
    from tcpa_fmi.orchestration.cli import main

    scenario, case, stop = LOOP_CASE
    fmu = tmp_path / "loop.fmu"
    assert main(["export-fmu", scenario, "--case", case, "-o", str(fmu), "--fmi", "2", "--fmu-dir", str(fmu_build),
                 "--platform", "linux64", "win64"]) == 0
    unzipdir = tmp_path / "loop"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unzipdir)
    md = read_model_description(str(unzipdir / "modelDescription.xml"))
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    assert len(outputs) >= 2
    opt = tmp_path / "loop.opt"
    opt.write_text(f"StartTime, 0.0\nStopTime, {stop!r}\nStepSize, {TS!r}\n", encoding="utf-8")
    traces = {}
    for system, command in (("linux", [str(importers["linux"])]), ("windows", [wine[0], str(importers["windows"])])):
        folder, suffix = BINARY[2][system]
        path = _windows_path if system == "windows" else str
        trace = tmp_path / f"loop.{system}.trace"
        args = [path(unzipdir / "binaries" / folder / f"{md.coSimulation.modelIdentifier}{suffix}"), md.guid,
                "file:///" + path(unzipdir / "resources").replace("\\", "/").lstrip("/"), "-", path(opt)]
        args += [f"out:{v.name}={v.valueReference}" for v in outputs]
        args += [f"step:{TS!r}", f"trace:{path(trace)}"]
        result = subprocess.run(command + args, capture_output=True, text=True, timeout=300,
                                env=wine[1] if system == "windows" else None)
        assert result.returncode == 0, (system, result.stdout[-2000:], result.stderr[-3000:])
        traces[system] = _values(trace)
    assert traces["linux"].shape == (round(stop / TS) + 1, len(outputs))
    assert np.ptp(traces["linux"], axis=0).max() > 1.0  # the loop moved (a 4 % step)
    assert np.array_equal(traces["windows"].view(np.uint64), traces["linux"].view(np.uint64))
