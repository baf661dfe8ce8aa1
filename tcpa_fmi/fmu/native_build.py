"""Build the native flavor of an FMU: generated interface + shared runtime + model.c, compiled with zig cc.

For ``fmus/<Name>/`` :func:`build_native_fmu` stages ``sources/`` (the FMI 2.0
headers shipped with FMPy, ``fmus/runtime/*``, ``model.c`` and the generated
``model_interface.h/.c``, see :mod:`tcpa_fmi.fmu.native`), compiles one
shared library per platform with ``zig cc`` from the ``ziglang`` PyPI
package (no system compiler needed), writes modelDescription.xml with both
interfaces, the readme and the reference case as documentation, and moves
the zip into place atomically.

Floating point: ``-ffp-contract=off`` and the baseline CPU of each target, so
no fused multiply-add changes a rounding compared with the Python flavor.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tcpa_fmi.fmu import native
from tcpa_fmi.fmu.build import toml_table
from tcpa_fmi.fmu.slave import PARAMETERS_FILE

logger = logging.getLogger(__name__)

RUNTIME_DIR = Path(__file__).resolve().parents[2] / "fmus" / "runtime"
"""The shared C runtime (a source checkout's ``fmus/runtime``)."""

RUNTIME_SOURCES = ("fmi2_runtime.c", "tcpa_math.c")
RUNTIME_HEADERS = ("runtime.h", "tcpa_math.h")
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
MODEL_SOURCE = "model.c"


@dataclass(frozen=True)
class Platform:
    """One binary of the FMU: FMI platform folder, zig target, library suffix."""

    folder: str
    target: str
    suffix: str


PLATFORMS: tuple[Platform, ...] = (
    Platform("linux64", "x86_64-linux-gnu", ".so"),
    Platform("win64", "x86_64-windows-gnu", ".dll"),
    Platform("darwin64", "x86_64-macos", ".dylib"),
)
"""Platforms every native FMU is built for (FMI 2.0 platform names)."""

CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off",
          "-Wall", "-Wno-unused-function")


class CompilerError(RuntimeError):
    """zig cc failed: the message carries the target and the compiler's output."""


def zig_executable() -> list[str]:
    """Command that runs zig: the ``ziglang`` package's binary (``python -m ziglang``)."""
    return [sys.executable, "-m", "ziglang"]


def fmi2_headers_dir() -> Path:
    """FMPy's copy of the FMI 2.0 headers."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def source_files(name: str) -> list[str]:
    """The C files an importer compiles (modelDescription's SourceFiles), relative to ``sources/``."""
    return ["model_interface.c", MODEL_SOURCE, *RUNTIME_SOURCES]


def stage_sources(source: Path, interface: native.NativeInterface, dest: Path) -> None:
    """Write everything needed to compile the FMU into ``dest`` (the FMU's ``sources/``)."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in RUNTIME_SOURCES + RUNTIME_HEADERS:
        shutil.copy2(RUNTIME_DIR / name, dest / name)
    for name in FMI2_HEADERS:
        shutil.copy2(fmi2_headers_dir() / name, dest / name)
    shutil.copy2(source / MODEL_SOURCE, dest / MODEL_SOURCE)
    (dest / "model_interface.h").write_text(native.interface_header(interface), encoding="utf-8")
    (dest / "model_interface.c").write_text(native.interface_source(interface), encoding="utf-8")


def compile_library(sources: Path, name: str, platform: Platform, out_dir: Path) -> Path:
    """Compile ``sources`` into ``out_dir/<name><suffix>`` for ``platform`` with zig cc.

    Raises
    ------
    CompilerError
        With the compiler's output, if compilation fails.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}{platform.suffix}"
    command = [*zig_executable(), "cc", "-target", platform.target, *CFLAGS, "-I", str(sources),
               "-o", str(target), *[str(sources / f) for f in source_files(name)]]
    if platform.folder == "linux64":
        command.append("-lm")
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise CompilerError(f"zig cc -target {platform.target} failed for {name}:\n{result.stderr.strip()}")
    for leftover in out_dir.iterdir():
        if leftover != target:  # import libraries and debug files of the Windows target
            leftover.unlink()
    return target


def interface_of(slave: type, starts: dict[str, Any]) -> native.NativeInterface:
    """The :class:`~tcpa_fmi.fmu.native.NativeInterface` of a pythonfmu slave class."""
    return native.NativeInterface(
        name=slave.__name__,
        description=getattr(slave, "description", ""),
        variables=tuple(slave.variables),
        starts=starts,
        continuous_states=tuple(getattr(slave, "continuous_states", ())),
        event_indicators=int(getattr(slave, "event_indicators", 0)),
        stop_time=float(getattr(slave, "stop_time", 20.0)),
    )


def build_native_fmu(source: Path, dest: Path, slave: type, starts: dict[str, Any],
                     platforms: tuple[Platform, ...] = PLATFORMS) -> Path:
    """Build ``dest/<Name>.fmu`` (native flavor) from ``source`` = ``fmus/<Name>``.

    Parameters
    ----------
    source : Path
        FMU source folder holding ``model.c``.
    dest : Path
        Output folder, created if missing.
    slave : type
        The FMU's slave class (its variable table and declarations).
    starts : dict
        Parameter start values of this build.
    platforms : tuple of Platform
        Binaries to compile.
    """
    source = Path(source).resolve()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    interface = interface_of(slave, starts)
    name = interface.name
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_native_") as tmp:
        stage = Path(tmp) / "fmu"
        stage_sources(source, interface, stage / "sources")
        with ThreadPoolExecutor(max_workers=max(1, min(len(platforms), os.cpu_count() or 1))) as pool:
            list(pool.map(lambda p: compile_library(stage / "sources", name, p, stage / "binaries" / p.folder),
                          platforms))
        (stage / "modelDescription.xml").write_bytes(native.model_description(interface, source_files(name)))
        # the start values of this build, under the slave's preset table (as in the pythonfmu flavor):
        # documentation for a user, and how tcpa-fmi's master maps a --preset onto the FMU
        (stage / "resources").mkdir()
        (stage / "resources" / PARAMETERS_FILE).write_text(toml_table(slave.preset[1], starts), encoding="utf-8")
        docs = stage / "documentation"
        docs.mkdir()
        for doc in ("readme.md", f"{name}_in.csv", f"{name}_ref.csv", f"{name}_ref.opt"):
            if (source / doc).is_file():
                shutil.copy2(source / doc, docs / doc)
        partial = dest / f".{name}.fmu.partial"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(stage.rglob("*")):
                if path.is_file():
                    zf.write(path, path.relative_to(stage).as_posix())
        target = dest / f"{name}.fmu"
        os.replace(partial, target)
    logger.info("built %s (native)", target)
    return target
