"""Where the FMU sources are, and where built FMUs and compiled loops go: a source checkout or an install.

A **source checkout** is the folder holding ``pyproject.toml`` and ``fmus/`` next to the
``tcpa_fmi`` package (an editable install included).  It keeps its own layout: FMU sources in
``fmus/``, built FMUs in ``fmus/build/``, the compiled C loops in ``_build/`` next to their modules
(falling back to the user cache when the checkout is read-only).

An **installed wheel** carries ``fmus/`` (sources, runtime, common C, reference CSVs; not
``fmus/build``) as the data package ``tcpa_fmi.fmu_sources``.  Nothing is ever written next to the
installed packages: built FMUs go to the per-user cache of :mod:`platformdirs`,
``user_cache_dir("tcpa-fmi")/fmus/<version>-<hash>``, the hash covering the FMU sources, the
runtime, the variable tables, the presets and the FMU generator, so an upgrade (or any edit) never
runs stale FMUs; the compiled C loops go to ``user_cache_dir("tcpa-fmi")/<loop>``.

Either way the environment variable ``TCPA_FMI_FMU_DIR`` names another build folder, and the
commands' ``--dest`` / ``--fmu-dir`` options override both.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import tcpa_fmi

FMU_DIR_VARIABLE = "TCPA_FMI_FMU_DIR"
"""Environment variable naming the folder of the built FMUs (``tcpa-fmi build``'s default ``--dest``)."""

PACKAGE_DIR = Path(tcpa_fmi.__file__).resolve().parent

INSTALLED_SOURCES = PACKAGE_DIR / "fmu_sources"
"""Where a wheel installs the repository's ``fmus/`` tree (the data package ``tcpa_fmi.fmu_sources``)."""


def checkout_root() -> Path | None:
    """The source checkout holding the running ``tcpa_fmi`` package, or None in an installed wheel."""
    root = PACKAGE_DIR.parent
    if (root / "pyproject.toml").is_file() and (root / "fmus").is_dir():
        return root
    return None


def fmu_sources_dir() -> Path:
    """Folder of the FMU sources: the checkout's ``fmus/``, or the installed ``tcpa_fmi.fmu_sources``.

    The folder need not exist (an install missing its data): callers check and say so.
    """
    root = checkout_root()
    return root / "fmus" if root is not None else INSTALLED_SOURCES


def user_cache() -> Path:
    """The per-user cache folder of tcpa-fmi (:func:`platformdirs.user_cache_dir`, e.g. ``~/.cache/tcpa-fmi``)."""
    import platformdirs

    return Path(platformdirs.user_cache_dir("tcpa-fmi", appauthor=False))


def _hashed_files() -> list[tuple[str, Path]]:
    sources = fmu_sources_dir()
    files = [(f"fmus/{p.relative_to(sources).as_posix()}", p) for p in sources.rglob("*")
             if p.is_file() and p.relative_to(sources).parts[0] != "build" and "__pycache__" not in p.parts]
    generator = PACKAGE_DIR / "fmu"
    files += [(f"tcpa_fmi/fmu/{p.relative_to(generator).as_posix()}", p) for p in generator.rglob("*")
              if p.is_file() and p.suffix in (".py", ".toml") and "__pycache__" not in p.parts]
    presets = PACKAGE_DIR / "presets"
    files += [(f"tcpa_fmi/presets/{p.name}", p) for p in presets.glob("*.toml")]
    return sorted(files)


def sources_hash() -> str:
    """First 16 hex digits of the SHA-256 of the FMU sources, runtime, variable tables, presets and generator."""
    digest = hashlib.sha256()
    for name, path in _hashed_files():
        digest.update(name.encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()[:16]


def default_fmu_dir() -> Path:
    """Folder of the built FMUs when no option names one.

    ``$TCPA_FMI_FMU_DIR`` if set; else the checkout's ``fmus/build``; else (an installed wheel)
    ``<user cache>/fmus/<version>-<sources hash>``.
    """
    named = os.environ.get(FMU_DIR_VARIABLE)
    if named:
        return Path(named)
    root = checkout_root()
    if root is not None:
        return root / "fmus" / "build"
    return user_cache() / "fmus" / f"{tcpa_fmi.__version__}-{sources_hash()}"


def loop_cache_dirs(name: str, checkout_folder: Path) -> list[Path]:
    """Candidate folders (first choice first) of a compiled C loop's cache ``name`` (``native_loop``, ...).

    In a source checkout ``checkout_folder`` (the ``_build/`` next to the loop's module), then the
    user cache; in an installed wheel only the user cache, so nothing is written into site-packages.
    """
    user = user_cache() / name
    return [checkout_folder, user] if checkout_root() is not None else [user]


RESULTS = Path("results")
"""The results root of ``run``, ``sweep`` and ``reproduce`` when none is named (relative to the working folder)."""

FMI3_SUBDIR = "fmi3"
"""Folder of the native FMI 3.0 FMUs under a build folder."""


def fmi3_dir(dest: Path) -> Path:
    """Folder of the native FMI 3.0 FMUs under the build folder ``dest``."""
    return Path(dest) / FMI3_SUBDIR
