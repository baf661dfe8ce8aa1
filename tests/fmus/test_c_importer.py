"""Every native FMU runs in a plain C importer, in a process without Python.

``tests/fmus/c_importer/importer.c`` (compiled here with the zig cc of the
native build) dlopens the FMU's linux64 binary, replays its Cross-Check case
(``<Name>_in.csv`` held piecewise, 1 ms steps to the StopTime of
``<Name>_ref.opt``) and writes the outputs at every communication point, which must equal every row
of ``<Name>_ref.csv`` to 1e-6 of each signal's range.  The binary must not
refer to any Python symbol (read with nm or llvm-nm: without either the test fails), nor bring an
interpreter in with its dependencies.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.util import read_csv

from tcpa_fmi.fmu.build import fmu_sources
from tcpa_fmi.fmu.native_build import fmi2_headers_dir, run_zig
from tests.conftest import REPO

NATIVE = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]
IMPORTER_SOURCE = Path(__file__).parent / "c_importer" / "importer.c"
TS = 0.001
"""Communication step of the replay [s]: the thesis's Ts and the StepSize of every ``<Name>_ref.opt``."""

pytestmark = pytest.mark.skipif(not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")),
                                reason="the importer runs the linux64 binary")


def _environment_without_python() -> dict[str, str]:
    """The current environment without anything that points a process at a Python installation."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("PYTHON") and k not in ("VIRTUAL_ENV", "CONDA_PREFIX", "LD_PRELOAD")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if p and Path(sys.executable).parent != Path(p))
    return env


@pytest.fixture(scope="module")
def importer(tmp_path_factory) -> Path:
    """The importer compiled for x86_64-linux-gnu."""
    exe = tmp_path_factory.mktemp("c_importer") / "importer"
    result = run_zig(["cc", "-target", "x86_64-linux-gnu", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror",
                      "-I", str(fmi2_headers_dir()), "-o", str(exe), str(IMPORTER_SOURCE), "-ldl", "-lm"])
    assert result.returncode == 0, result.stderr
    return exe


SYMBOL_TOOLS = ("nm", "llvm-nm")
"""Tools that list a shared library's undefined dynamic symbols (``-D --undefined-only``), the first found used."""


def _undefined_symbols(library: Path) -> list[str]:
    """Undefined dynamic symbols of ``library``, read by the first of :data:`SYMBOL_TOOLS` on PATH.

    Raises
    ------
    AssertionError
        None of the tools is installed: the check cannot be made, so the test fails rather than pass unchecked.
    """
    tool = next((found for found in map(shutil.which, SYMBOL_TOOLS) if found), None)
    assert tool, f"none of {', '.join(SYMBOL_TOOLS)} is on PATH: install binutils or llvm to check the symbols"
    result = subprocess.run([tool, "-D", "--undefined-only", str(library)], capture_output=True, text=True,
                            check=True)
    return [line.split()[-1] for line in result.stdout.splitlines() if line.strip()]


def test_undefined_symbols_without_a_tool_fail(monkeypatch, tmp_path):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(AssertionError, match="none of nm, llvm-nm is on PATH"):
        _undefined_symbols(tmp_path / "missing.so")


def test_undefined_symbols_lists_libc_of_a_shared_library(importer, tmp_path):
    library = tmp_path / "libprobe.so"
    (tmp_path / "probe.c").write_text("#include <math.h>\ndouble probe(double x) { return sin(x); }\n")
    result = run_zig(["cc", "-target", "x86_64-linux-gnu", "-shared", "-fPIC", "-o", str(library),
                      str(tmp_path / "probe.c"), "-lm"])
    assert result.returncode == 0, result.stderr
    assert "sin" in [s.split("@")[0] for s in _undefined_symbols(library)]


def _python_symbols(symbols: list[str]) -> list[str]:
    return [s for s in symbols if s.split("@")[0].lstrip("_").startswith("Py")]


def test_python_symbol_filter():
    assert _python_symbols(["Py_Initialize", "_Py_Dealloc", "PyFloat_FromDouble@Base", "sin", "calloc@GLIBC_2.2.5",
                            "fmi2Pyramid"]) == ["Py_Initialize", "_Py_Dealloc", "PyFloat_FromDouble@Base"]


def _replay(importer: Path, fmu: Path, name: str, tmp_path: Path, env: dict[str, str]) -> dict[str, float]:
    """Replay ``name``'s reference case with the C importer; each output's largest error over every row of
    ``<Name>_ref.csv`` (the importer's trace at the row's communication point), in units of its range."""
    md = read_model_description(str(fmu))
    unzipdir = Path(extract(str(fmu), unzipdir=str(tmp_path / "fmu")))
    library = unzipdir / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    assert library.is_file()
    folder = REPO / "fmus" / name
    variables = {v.name: v for v in md.modelVariables}
    ref = read_csv(str(folder / f"{name}_ref.csv"))
    outputs = list(ref.dtype.names[1:])
    inputs_csv = folder / f"{name}_in.csv"
    inputs = list(read_csv(str(inputs_csv)).dtype.names[1:]) if inputs_csv.is_file() else []
    for signal in inputs + outputs:
        assert variables[signal].type == "Real", signal
    command = [str(importer), str(library), md.guid, (unzipdir / "resources").as_uri(),
               str(inputs_csv) if inputs else "-", str(folder / f"{name}_ref.opt")]
    command += [f"in:{n}={variables[n].valueReference}" for n in inputs]
    command += [f"out:{n}={variables[n].valueReference}" for n in outputs]
    trace = tmp_path / f"{name}_trace.txt"
    result = subprocess.run([*command, f"step:{TS!r}", f"trace:{trace}"], capture_output=True, text=True, env=env,
                            cwd=tmp_path, timeout=120)
    assert result.returncode == 0, result.stderr
    final = {n: float(v) for n, v in (line.split() for line in result.stdout.splitlines())}
    assert sorted(final) == sorted(outputs)
    points = np.array([[int(word, 16) for word in line.split()] for line in trace.read_text().splitlines()],
                      dtype=np.uint64).view(np.float64)
    start = float(dict(line.split(",") for line in (folder / f"{name}_ref.opt").read_text().splitlines())["StartTime"])
    k = np.rint((ref["time"] - start) / TS).astype(int)
    np.testing.assert_allclose(start + k * TS, ref["time"], rtol=0, atol=1e-9 * TS)  # every row is a point
    assert k.max() == len(points) - 1 and np.all(k >= 0)
    np.testing.assert_array_equal(points[-1], [final[n] for n in outputs])
    return {n: float(np.max(np.abs(points[k, i] - ref[n]))) / max(float(np.ptp(ref[n])), 1e-12)
            for i, n in enumerate(outputs)}


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_native_fmu_reproduces_its_reference_in_a_c_importer_without_python(native_fmu_dir, importer, tmp_path,
                                                                           name):
    fmu = native_fmu_dir / f"{name}.fmu"
    unzipped = Path(extract(str(fmu), unzipdir=str(tmp_path / "nm")))
    symbols = _undefined_symbols(unzipped / "binaries" / "linux64" / f"{name}.so")
    assert symbols and _python_symbols(symbols) == []
    errors = _replay(importer, fmu, name, tmp_path, _environment_without_python())
    # measured over every row: <= 1.4e-11 of the range (Pid2Dof), 1.3e-12 (DobPiController), the rest <= 1e-13;
    # 1e-9 is the agreement SPEC 6 asks of the two flavors that wrote the references
    assert max(errors.values()) <= 1e-9, f"{name}: outputs differ from {name}_ref.csv (units of range): {errors}"


def _libpython() -> Path | None:
    """The shared libpython of the interpreter this venv is based on (None for a static build)."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    path = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    return path if path.is_file() else None


@pytest.mark.skipif(_libpython() is None, reason="this Python has no shared libpython to preload")
@pytest.mark.parametrize("name", ["TcpaPlant", "PiController"])
def test_pythonfmu_flavor_runs_in_a_c_importer_with_libpython_preloaded(fmu_dir, importer, tmp_path, name):
    """The README's recipe for a non-Python host: LD_PRELOAD libpython, PYTHONHOME its prefix."""
    env = _environment_without_python()
    env["LD_PRELOAD"] = str(_libpython())
    env["PYTHONHOME"] = sys.base_prefix
    errors = _replay(importer, fmu_dir / f"{name}.fmu", name, tmp_path, env)
    assert max(errors.values()) <= 1e-6, errors
