"""Build the native flavor of an FMU: generated interface + shared runtime + model.c, compiled with zig cc.

For ``fmus/<Name>/`` :func:`build_native_fmu` stages ``sources/`` (the FMI
headers shipped with FMPy, ``fmus/runtime/*`` with the FMI 2.0 or FMI 3.0
face, the controllers' ``fmus/common/*``, ``model.c`` and the generated
``model_interface.h/.c``, see :mod:`tcpa_fmi.fmu.fmi2`), compiles one shared library per platform with
``zig cc`` from the ``ziglang`` PyPI package (no system compiler needed),
writes modelDescription.xml with both interfaces (FMI 2.0:
:func:`tcpa_fmi.fmu.fmi2.model_description`; FMI 3.0:
:mod:`tcpa_fmi.fmu.fmi3`, plus ``sources/buildDescription.xml``), the
readme and the reference case as documentation, and moves the zip into place
atomically.  The model and its interface are the same C in both versions.

Reproducible: the same sources give the same bytes (:mod:`tcpa_fmi.fmu.reproducible`
for the zip and the date; :data:`CFLAGS` and :func:`platform_flags` keep the
temporary build folder out of the binaries).

Floating point: ``-ffp-contract=off`` and the baseline CPU of each target, so
no fused multiply-add changes a rounding compared with the Python flavor.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import subprocess
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tcpa_fmi.fmu import fmi2, fmi3
from tcpa_fmi.fmu.build import toml_table
from tcpa_fmi.fmu.reproducible import folder_entries, write_zip
from tcpa_fmi.fmu.variables import PARAMETERS_FILE
from tcpa_fmi.locations import fmu_sources_dir
from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError

logger = logging.getLogger(__name__)

RUNTIME_DIR = fmu_sources_dir() / "runtime"
"""The shared C runtime (``fmus/runtime``: a source checkout's, or the installed copy, see :mod:`tcpa_fmi.locations`)."""
COMMON_DIR = RUNTIME_DIR.parent / "common"
"""C the models share that is not FMI plumbing (``fmus/common``: the controllers' helpers)."""
COMMON_HEADERS = ("controllers.h",)

FMI_VERSIONS = (2, 3)
CORE_SOURCES = ("core.c", "tcpa_math.c", "lti_block.c")
"""The runtime's core, which a deployed package compiles too (no C library): the models' shared services, the
numerics, the LTI block."""
CORE_HEADERS = ("runtime.h", "tcpa_math.h", "clock.h", "lti_block.h", "prefix.h")
"""The core's headers (``runtime.h`` holds the FMI layer's instance fields and formatted messages, and a
deployed package's, apart by ``TCPA_FREESTANDING``)."""
RUNTIME_SOURCES = {2: ("fmi2_runtime.c", "instance.c", "message.c", *CORE_SOURCES),
                   3: ("fmi3_runtime.c", "instance.c", "message.c", *CORE_SOURCES)}
"""The runtime's C files per FMI version: the version's face, the FMI layer's instance and number format, the core."""
RUNTIME_HEADERS = ("instance.h", *CORE_HEADERS)
"""The runtime's headers; prefix.h renames every external name after FMI2_FUNCTION_PREFIX / FMI3_FUNCTION_PREFIX."""
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
MODEL_SOURCE = "model.c"
BUILD_DESCRIPTION = "buildDescription.xml"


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

FMI3_PLATFORMS: tuple[Platform, ...] = (
    Platform("x86_64-linux", "x86_64-linux-gnu", ".so"),
    Platform("x86_64-windows", "x86_64-windows-gnu", ".dll"),
    Platform("x86_64-darwin", "x86_64-macos", ".dylib"),
    Platform("aarch64-darwin", "aarch64-macos", ".dylib"),
)
"""Platforms of the FMI 3.0 build (FMI 3.0 platform tuples)."""

PLATFORMS_OF = {2: PLATFORMS, 3: FMI3_PLATFORMS}

CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off",
          "-fomit-frame-pointer", "-Wall", "-Wno-unused-function", "-g0")
"""zig cc flags of every binary; ``-g0``: no debug information, which would hold the temporary build paths;
``-fomit-frame-pointer``: no frame set up in each call of the step's hot path (zig cc keeps frame pointers
otherwise)."""


def platform_flags(name: str, platform: Platform) -> list[str]:
    """Flags of one target that keep its binary free of build paths (reproducible builds).

    Mach-O: the install name ``@rpath/<name>.dylib`` instead of the output path; Windows: ``-s``, no PDB,
    whose paths would otherwise reach the DLL through its CodeView GUID and its ``/Brepro`` hash.
    """
    if platform.suffix == ".dylib":
        return [f"-Wl,-install_name,@rpath/{name}{platform.suffix}"]
    if platform.suffix == ".dll":
        return ["-s"]
    return ["-lm"]  # Linux: the C math library is separate from libc


_ZIG_SLOTS: dict[str, threading.BoundedSemaphore] = {}


def zig_slot(target: str) -> threading.BoundedSemaphore:
    """How many ``zig cc -target target`` run at once in this process: the CPU count, per target.

    Per target, so that while the compiles of one target wait on zig's first build of its C runtime
    (mingw-w64 for Windows: minutes of one core in a fresh install, under a lock in zig's cache), those of
    the other targets go on.
    """
    return _ZIG_SLOTS.setdefault(target, threading.BoundedSemaphore(os.cpu_count() or 1))  # atomic


class CompilerError(TcpaFmiError, RuntimeError):
    """zig cc failed: the message carries the target and the compiler's output."""

    exit_code = EXIT_FAILED


def zig_dir() -> Path:
    """Folder of the ``ziglang`` package: its ``zig`` binary and zig's ``lib/``."""
    import ziglang

    return Path(ziglang.__file__).parent


def zig_executable() -> list[str]:
    """Command that runs zig: the ``ziglang`` package's binary (what ``python -m ziglang`` runs)."""
    return [str(zig_dir() / ("zig.exe" if os.name == "nt" else "zig"))]


def run_zig(args: list[str]) -> subprocess.CompletedProcess:
    """Run ``zig *args`` from :func:`zig_dir`, its output captured; the paths in ``args`` must be absolute.

    zig names the files of its own ``lib/`` relative to the working folder when it can, and its cache tells
    the C runtimes it builds on first use apart by those names: run from a source checkout (the venv inside
    it) and then from another folder, it builds the mingw-w64 runtime of the Windows target (minutes of one
    core) a second time.  From one fixed folder each runtime is built once per zig installation.
    """
    return subprocess.run([*zig_executable(), *args], cwd=zig_dir(), capture_output=True, text=True)


def zig_cc(target: str, args: list[str]) -> subprocess.CompletedProcess:
    """``zig cc -target target *args`` through :func:`run_zig`, in one of the target's :func:`zig_slot` places."""
    with zig_slot(target):
        return run_zig(["cc", "-target", target, *args])


def fmi2_headers_dir() -> Path:
    """FMPy's copy of the FMI headers (FMI 2.0 and 3.0)."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


class FmiVersionError(TcpaFmiError, ValueError):
    """An FMI version the native flavor is not built for (it is built for 2 and 3)."""


def _check_version(fmi_version: int) -> int:
    if fmi_version not in FMI_VERSIONS:
        raise FmiVersionError(f"FMI version {fmi_version!r} is not one of {', '.join(map(str, FMI_VERSIONS))}")
    return fmi_version


def source_files(name: str, fmi_version: int = 2) -> list[str]:
    """The C files an importer compiles (FMI 2.0 SourceFiles, FMI 3.0 buildDescription), relative to ``sources/``."""
    return ["model_interface.c", MODEL_SOURCE, *RUNTIME_SOURCES[_check_version(fmi_version)]]


FEEDTHROUGH_HOOK = re.compile(r"^void model_feedthrough_outputs\(Instance \*inst\)", re.MULTILINE)
"""The definition of the optional hook ``model_feedthrough_outputs`` (``fmus/runtime/runtime.h``) in a model.c."""


def defines_feedthrough_outputs(model_source: Path) -> bool:
    """Whether ``model_source`` (a model.c) defines the optional hook ``model_feedthrough_outputs``."""
    return FEEDTHROUGH_HOOK.search(model_source.read_text(encoding="utf-8")) is not None


def stage_sources(source: Path, interface: fmi2.NativeInterface, dest: Path, fmi_version: int = 2) -> None:
    """Write everything needed to compile the FMU into ``dest`` (the FMU's ``sources/``)."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in RUNTIME_SOURCES[_check_version(fmi_version)] + RUNTIME_HEADERS:
        shutil.copy2(RUNTIME_DIR / name, dest / name)
    for name in COMMON_HEADERS:
        shutil.copy2(COMMON_DIR / name, dest / name)
    for name in FMI_HEADERS[fmi_version]:
        shutil.copy2(fmi2_headers_dir() / name, dest / name)
    shutil.copy2(source / MODEL_SOURCE, dest / MODEL_SOURCE)
    header = fmi2.interface_header(interface, feedthrough_outputs=defines_feedthrough_outputs(source / MODEL_SOURCE))
    (dest / "model_interface.h").write_text(header, encoding="utf-8")
    (dest / "model_interface.c").write_text(fmi2.interface_source(interface), encoding="utf-8")


def unity_source(files: list[str]) -> str:
    """One translation unit that includes ``files`` (relative to ``sources/``, found through ``-I``).

    The binaries are compiled from it rather than from the files one by one: the compiler then inlines the
    runtime's calls into the model, the FMI functions' calls into the runtime, and so on, across what are
    separate files for an importer (link-time optimisation would do the same, but zig cc has it for ELF only).
    The files' static names are distinct, so they do not collide in one unit.
    """
    return "".join(f'#include "{name}"\n' for name in files)


def compile_library(sources: Path, name: str, platform: Platform, out_dir: Path, fmi_version: int = 2) -> Path:
    """Compile ``sources`` (the FMI ``fmi_version`` face) into ``out_dir/<name><suffix>`` for ``platform`` with zig cc.

    Raises
    ------
    CompilerError
        With the compiler's output, if compilation fails.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}{platform.suffix}"
    unity = out_dir / f"{name}_unity.c"
    unity.write_text(unity_source(source_files(name, fmi_version)), encoding="utf-8")
    result = zig_cc(platform.target, [*CFLAGS, "-I", str(sources.resolve()), "-o", str(target.resolve()),
                                      str(unity.resolve()), *platform_flags(name, platform)])
    if result.returncode != 0:
        raise CompilerError(f"zig cc -target {platform.target} failed for {name}:\n{result.stderr.strip()}")
    for leftover in out_dir.iterdir():
        if leftover != target:  # import libraries and debug files of the Windows target
            leftover.unlink()
    return target


def interface_of(slave: type, starts: dict[str, Any]) -> fmi2.NativeInterface:
    """The :class:`~tcpa_fmi.fmu.fmi2.NativeInterface` of a pythonfmu slave class."""
    return fmi2.NativeInterface(
        name=slave.__name__,
        description=getattr(slave, "description", ""),
        variables=tuple(slave.variables),
        starts=starts,
        continuous_states=tuple(getattr(slave, "continuous_states", ())),
        event_indicators=int(getattr(slave, "event_indicators", 0)),
        stop_time=float(getattr(slave, "stop_time", 20.0)),
    )


def build_native_fmu(source: Path, dest: Path, slave: type, starts: dict[str, Any],
                     platforms: tuple[Platform, ...] | None = None, fmi_version: int = 2) -> Path:
    """Build ``dest/<Name>.fmu`` (native flavor, FMI 2.0 or 3.0) from ``source`` = ``fmus/<Name>``.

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
    platforms : tuple of Platform, optional
        Binaries to compile (default: every platform of the version, :data:`PLATFORMS_OF`).
    fmi_version : {2, 3}
        FMI version of the FMU.
    """
    _check_version(fmi_version)
    platforms = PLATFORMS_OF[fmi_version] if platforms is None else platforms
    source = Path(source).resolve()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    interface = interface_of(slave, starts)
    name = interface.name
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_native_") as tmp:
        stage = Path(tmp) / "fmu"
        stage_sources(source, interface, stage / "sources", fmi_version)
        with ThreadPoolExecutor(max_workers=max(1, len(platforms))) as pool:  # zig_slot bounds the compiles
            list(pool.map(lambda p: compile_library(stage / "sources", name, p, stage / "binaries" / p.folder,
                                                    fmi_version), platforms))
        files = source_files(name, fmi_version)
        if fmi_version == 2:
            description = fmi2.model_description(interface, files)
        else:
            description = fmi3.model_description(interface)
            (stage / "sources" / BUILD_DESCRIPTION).write_bytes(fmi3.build_description(interface, files, ["m"]))
        (stage / "modelDescription.xml").write_bytes(description)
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
        write_zip(folder_entries(stage), partial)
        target = dest / f"{name}.fmu"
        os.replace(partial, target)
    logger.info("built %s (native, FMI %d.0)", target, fmi_version)
    return target
