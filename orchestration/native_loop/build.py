"""Compile the co-simulation core ``orchestration/core/cosim.c`` with zig cc into a shared library, cached.

The library is built on first use with the toolchain of the native FMUs
(``zig cc`` from the ``ziglang`` PyPI package, see
:mod:`tcpa_fmi.fmu.native_build`) for the host, into the first writable of

1. ``orchestration/native_loop/_build/`` next to this module, in a source
   checkout only, and
2. ``native_loop`` in the user cache folder (:func:`tcpa_fmi.locations.user_cache`,
   e.g. ``~/.cache/tcpa-fmi``); an installed package never writes next to itself,

as ``tcpa_loop-<hash><suffix>`` where the hash covers the sources, the flags
and the host.  A library already present in either folder is reused.  The
compiler writes into a temporary folder of its own, from which the library is renamed into place, so
processes building at the same time (the FRA's workers) never load a half-written file nor remove each
other's temporary files.
"""

from __future__ import annotations

import hashlib
import logging
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path

from tcpa_fmi.orchestration.errors import SimulationError

logger = logging.getLogger(__name__)

CORE_DIR = Path(__file__).resolve().parents[1] / "core"
SOURCE = CORE_DIR / "cosim.c"
"""The C source of the loop (the co-simulation core; its header ``cosim.h`` beside it)."""
HEADER = CORE_DIR / "cosim.h"
EXTRA_SOURCES = (CORE_DIR / "csv_rows.c", CORE_DIR / "csv_rows.h", CORE_DIR / "me_step.c", CORE_DIR / "me_step.h",
                 CORE_DIR / "me_cvode.c", CORE_DIR / "me_cvode.h", CORE_DIR / "fmi3_calls.c", CORE_DIR / "paced.c",
                 CORE_DIR / "cosim_start.c", CORE_DIR / "cosim_start.h", CORE_DIR / "window_metrics.c",
                 CORE_DIR / "window_metrics.h")
"""Compiled into the library beside the core (not into the loop FMU): a run's start (``cosim_start.c``:
reset and initialisation, :mod:`tcpa_fmi.orchestration.native_loop.start`), a sweep's metrics of a run
(``window_metrics.c``, :mod:`tcpa_fmi.orchestration.native_loop.window_metrics`), the CSV writer of the results, the
model-exchange stepper (``me_step.c``, :mod:`tcpa_fmi.orchestration.model_exchange`) with its CVODE calls
(``me_cvode.c``: SUNDIALS' functions reached through pointers the caller resolves from FMPy's SUNDIALS
libraries, nothing of SUNDIALS compiled or linked here) and the FMI 3.0 adapters of
the core's calls (``fmi3_calls.c``), the real-time pacing of the core (``paced.c``,
:mod:`tcpa_fmi.orchestration.native_loop.realtime`)."""

CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-ffp-contract=off", "-fomit-frame-pointer", "-Wall", "-Wextra",
          "-DCOSIM_SHARED_LIBRARY")
"""As the native FMUs' flags (no fused multiply-add, no frame pointers), with the entry point ``cosim_run``
exported."""


class NativeLoopBuildError(SimulationError):
    """The native master loop could not be compiled; the message carries the compiler's output."""


def library_suffix() -> str:
    """Shared-library suffix of the host."""
    if sys.platform == "win32":
        return ".dll"
    return ".dylib" if sys.platform == "darwin" else ".so"


def library_name(source: Path = SOURCE) -> str:
    """File name of the library: ``tcpa_loop-<hash of source, header, flags and host><suffix>``."""
    digest = hashlib.sha256(source.read_bytes())
    digest.update(HEADER.read_bytes())
    for extra in EXTRA_SOURCES:
        digest.update(extra.read_bytes())
    digest.update(" ".join(CFLAGS).encode())
    digest.update(f"{sys.platform}-{platform.machine()}".encode())
    return f"tcpa_loop-{digest.hexdigest()[:16]}{library_suffix()}"


def cache_dirs() -> list[Path]:
    """Candidate cache folders, first choice first."""
    from tcpa_fmi.locations import loop_cache_dirs

    return loop_cache_dirs("native_loop", Path(__file__).with_name("_build"))


def writable(folder: Path) -> bool:
    """Whether ``folder`` exists (made if need be) and may be written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def build_library(source: Path = SOURCE) -> Path:
    """Path of the compiled loop library, compiling it first if no cache folder holds it.

    Raises
    ------
    NativeLoopBuildError
        If zig cc fails (or is missing) or no cache folder is writable.
    """
    from tcpa_fmi.fmu.native_build import run_zig

    name = library_name(source)
    folders = cache_dirs()
    for folder in folders:
        if (folder / name).is_file():
            return folder / name
    folder = next((f for f in folders if writable(f)), None)
    if folder is None:
        raise NativeLoopBuildError(f"no writable folder for the native master loop among "
                                   f"{', '.join(map(str, folders))}; run with --loop python")
    # compiled in a folder of its own, beside the target: the linker's temporary files and, on Windows,
    # zig's import library and debug files stay in it, out of reach of another process building at once
    private = Path(tempfile.mkdtemp(prefix=f".{name}.", suffix=".partial", dir=folder))
    arguments = ["cc", *CFLAGS, "-I", str(CORE_DIR), "-o", str(private.resolve() / name), str(Path(source).resolve()),
                 *[str(f) for f in EXTRA_SOURCES if f.suffix == ".c"]]
    try:
        result = run_zig(arguments)
        if result.returncode != 0:
            raise NativeLoopBuildError(f"zig cc failed to build the native master loop {source} "
                                       f"(run with --loop python to do without it):\n{result.stderr.strip()}")
        os.replace(private / name, folder / name)
    finally:
        shutil.rmtree(private, ignore_errors=True)
    logger.info("built the native master loop %s", folder / name)
    return folder / name
