"""Compile the loop FMU's C (``loop.c`` + ``loop_fmi2.c`` or ``loop_fmi3.c``) with zig cc, cached.

The library does not depend on the scenario (that is all in ``resources/loop.cfg``),
so each (FMI version, platform) is compiled once per source and reused: with
the native FMUs' toolchain (``zig cc`` from the ``ziglang`` PyPI package,
:mod:`tcpa_fmi.fmu.native_build`) for the platforms of the native FMUs of that
FMI version, into the first writable of

1. ``orchestration/export_fmu/_build/`` next to this module, and
2. the user cache folder (``$XDG_CACHE_HOME/tcpa-fmi/export_fmu``, ``~/.cache/...``
   or ``%LOCALAPPDATA%\\tcpa-fmi\\export_fmu``),

as ``loop<version>-<target>-<hash><suffix>``, the hash covering the sources,
the FMI headers and the flags.  The compiler writes into a temporary folder
and the library is renamed into place, so exports running at the same time
never read a half-written library.
"""

from __future__ import annotations

import hashlib
import logging
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Sequence

from tcpa_fmi.fmu.native_build import (FMI_HEADERS, PLATFORMS_OF, CompilerError, Platform, fmi2_headers_dir,
                                       zig_executable)

logger = logging.getLogger(__name__)

HERE = Path(__file__).resolve().parent
CORE_SOURCES = ("loop.c",)
HEADERS = ("loop.h",)
FACES = {2: "loop_fmi2.c", 3: "loop_fmi3.c"}
CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off", "-Wall", "-Wextra")
"""As the native FMUs' flags: the loop copies doubles only, but its C stays as strict as theirs."""


def source_files(fmi_version: int) -> list[str]:
    """The C files of the loop FMU of ``fmi_version`` (compiled together; headers beside them)."""
    return [*CORE_SOURCES, FACES[fmi_version]]


def source_paths(fmi_version: int) -> list[Path]:
    """Every file ``sources/`` of the loop FMU holds: C files, loop.h and the FMI headers of both versions.

    loop.c reaches the components through the function types of both versions, so both sets of headers
    are needed whatever the loop's own version.
    """
    headers = [fmi2_headers_dir() / name for version in (2, 3) for name in FMI_HEADERS[version]]
    return [HERE / name for name in source_files(fmi_version) + list(HEADERS)] + headers


def cache_dirs() -> list[Path]:
    """Candidate cache folders, first choice first."""
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        user = Path(os.environ["LOCALAPPDATA"]) / "tcpa-fmi"
    else:
        user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "tcpa-fmi"
    return [HERE / "_build", user / "export_fmu"]


def library_name(fmi_version: int, platform: Platform) -> str:
    """``loop<version>-<target>-<hash of sources, headers, flags><suffix>``."""
    digest = hashlib.sha256()
    for path in source_paths(fmi_version):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    digest.update(" ".join(CFLAGS).encode())
    return f"loop{fmi_version}-{platform.target}-{digest.hexdigest()[:16]}{platform.suffix}"


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def _compile(fmi_version: int, platform: Platform, folder: Path, name: str) -> Path:
    """Compile in a private temporary folder (zig writes import libraries and debug files beside its
    output on Windows), then move the library into ``folder`` under ``name``."""
    include = [arg for d in sorted({str(HERE), str(fmi2_headers_dir())}) for arg in ("-I", d)]
    with tempfile.TemporaryDirectory(prefix=f".{name}.", dir=folder) as tmp:
        target = Path(tmp) / f"loop{platform.suffix}"
        command = [*zig_executable(), "cc", "-target", platform.target, *CFLAGS, *include, "-o", str(target),
                   *[str(HERE / f) for f in source_files(fmi_version)]]
        if "linux" in platform.target:
            command += ["-lm", "-ldl"]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise CompilerError(f"zig cc -target {platform.target} failed for the FMI {fmi_version}.0 loop FMU:\n"
                                f"{result.stderr.strip()}")
        os.replace(target, folder / name)
    logger.info("built the loop library %s", folder / name)
    return folder / name


def loop_libraries(fmi_version: int, platforms: Sequence[Platform] | None = None) -> dict[Platform, Path]:
    """The compiled loop library per platform (default: every platform of the native FMUs of the version).

    Raises
    ------
    CompilerError
        If zig cc fails.
    OSError
        If no cache folder is writable and a library is missing.
    """
    platforms = tuple(PLATFORMS_OF[fmi_version] if platforms is None else platforms)
    found: dict[Platform, Path] = {}
    missing = []
    for platform in platforms:
        name = library_name(fmi_version, platform)
        hit = next((folder / name for folder in cache_dirs() if (folder / name).is_file()), None)
        if hit is None:
            missing.append((platform, name))
        else:
            found[platform] = hit
    if missing:
        folder = next((f for f in cache_dirs() if _writable(f)), None)
        if folder is None:
            raise OSError(f"no writable folder for the loop libraries among {', '.join(map(str, cache_dirs()))}")
        with ThreadPoolExecutor(max_workers=max(1, min(len(missing), os.cpu_count() or 1))) as pool:
            built = list(pool.map(lambda item: _compile(fmi_version, item[0], folder, item[1]), missing))
        found.update({platform: path for (platform, _), path in zip(missing, built)})
    return {platform: found[platform] for platform in platforms}
