"""Building the FMUs of ``fmus/``: which (flavor, FMI version) pairs, and the builds themselves.

Native FMI 2.0 FMUs go to the build folder, native FMI 3.0 FMUs to its ``fmi3/``
(:func:`tcpa_fmi.locations.fmi3_dir`), pythonfmu FMUs (FMI 2.0 only) to its ``python/``.  Used by
``tcpa-fmi build`` and ``reproduce``, by :func:`tcpa_fmi.build` and :func:`tcpa_fmi.fmu_path`, and by the
tests' build fixture.
"""

from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Callable

from tcpa_fmi.errors import TcpaFmiError
from tcpa_fmi.fmu.build import FLAVORS
from tcpa_fmi.locations import fmi3_dir, fmu_sources_dir
from tcpa_fmi.orchestration.errors import MissingFmuError

logger = logging.getLogger(__name__)

NATIVE_BUILDS_AT_ONCE = 16
"""Native FMU builds in flight at once: enough that every target's compiles find work while another target
waits on zig (:func:`tcpa_fmi.fmu.native_build.zig_slot` bounds the compilers per target)."""

class BuildOptionError(TcpaFmiError, ValueError):
    """A combination of build options that names no FMU to build (``--flavor python --fmi 3``)."""


def targets(flavors: tuple[str, ...], fmi_versions: tuple[int, ...]) -> list[tuple[str, int]]:
    """The (flavor, FMI version) pairs to build; the pythonfmu flavor exists as FMI 2.0 only.

    Raises
    ------
    BuildOptionError
        If a flavor or version is unknown, or no pair remains (pythonfmu asked for as FMI 3.0 only).
    """
    for flavor in flavors:
        if flavor not in FLAVORS:
            raise BuildOptionError(f"flavor {flavor!r}: must be one of {', '.join(FLAVORS)}")
    for version in fmi_versions:
        if version not in (2, 3):
            raise BuildOptionError(f"fmi = {version!r}: must be 2 or 3")
    pairs = [(flavor, version) for flavor in flavors for version in fmi_versions
             if not (flavor == "python" and version == 3)]
    if not pairs:
        raise BuildOptionError("the pythonfmu flavor is FMI 2.0 only: --flavor python needs --fmi 2 or all")
    return pairs


def build_all(dest: Path, names: list[str] | None = None, preset: str | None = None,
              flavors: tuple[str, ...] = FLAVORS, fmi_versions: tuple[int, ...] = (2,),
              on_built: Callable[[Path], None] | None = None) -> list[Path]:
    """Build the named FMUs (all if None) in each flavor and FMI version.

    Parameters
    ----------
    dest : Path
        Build folder: native FMI 2.0 into it, native FMI 3.0 into ``dest/fmi3``, pythonfmu (FMI 2.0) into
        ``dest/python``.
    names : list of str, optional
        FMU names (default: every source of :func:`tcpa_fmi.locations.fmu_sources_dir`).
    preset : str, optional
        Preset name or ``.toml`` whose tables override the thesis start values.
    flavors, fmi_versions : tuple
        What to build; the default is what the scenarios run on (both flavors, FMI 2.0).
    on_built : callable, optional
        Called with each FMU's path as it is built (the CLI prints it); each is also logged at INFO.

    Returns
    -------
    list of Path
        The built FMUs, in the order of the sources and then the (flavor, version) pairs.

    Raises
    ------
    MissingFmuError
        An unknown name, or the FMU sources are missing.
    BuildOptionError
        No (flavor, version) pair to build.
    """
    from functools import partial

    from tcpa_fmi.fmu.build import build_fmu, build_native, flavor_dir, fmu_sources

    dest = Path(dest)
    builders = {("native", 2): (build_native, flavor_dir(dest, "native")),
                ("native", 3): (partial(build_native, fmi_version=3), fmi3_dir(dest)),
                ("python", 2): (build_fmu, flavor_dir(dest, "python"))}
    pairs = targets(tuple(flavors), tuple(fmi_versions))
    source_dir = fmu_sources_dir()
    if not source_dir.is_dir():
        raise MissingFmuError(f"FMU sources not found at {source_dir}: the installed package lacks its fmus/ "
                              f"data (reinstall it, or build from a source checkout)")
    sources = fmu_sources(source_dir)
    known = {s.name for s in sources}
    unknown = sorted(set(names or []) - known)
    if unknown:
        raise MissingFmuError(f"no FMU source named {', '.join(unknown)} (known: {', '.join(sorted(known))})")
    jobs = [(source, flavor, version) for source in sources if not names or source.name in names
            for flavor, version in pairs]

    def build(job: tuple[Path, str, int]) -> Path:
        source, flavor, version = job
        builder, folder = builders[flavor, version]
        return builder(source, folder, preset)

    def done(job: tuple[Path, str, int], path: Path) -> None:
        built[job] = path
        logger.info("built %s", path)
        if on_built is not None:
            on_built(path)

    built: dict[tuple[Path, str, int], Path] = {}
    with ThreadPoolExecutor(max_workers=NATIVE_BUILDS_AT_ONCE) as pool:
        # the native builds run in the pool (each waits on its zig processes); the pythonfmu builds, which
        # import their slave scripts and so are not thread-safe, run here in the meantime
        native = {job: pool.submit(build, job) for job in jobs if job[1] == "native"}
        try:
            for job in jobs:
                if job not in native:
                    done(job, build(job))
            for job, future in native.items():
                done(job, future.result())
        except BaseException:
            pool.shutdown(cancel_futures=True)  # the builds not started yet; those running end their compile
            raise
    return [built[job] for job in jobs]
