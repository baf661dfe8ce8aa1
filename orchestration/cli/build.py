"""``tcpa-fmi build``: build every FMU of ``fmus/`` into ``fmus/build/`` (an installed wheel: the user cache).

Native FMI 2.0 FMUs go to ``DEST``, native FMI 3.0 FMUs to ``DEST/fmi3``,
pythonfmu FMUs (FMI 2.0 only) to ``DEST/python``.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from rich.console import Console

from tcpa_fmi.orchestration.cli.paths import add_flavor, default_fmu_dir, flavors_of, fmu_sources_dir
from tcpa_fmi.orchestration.errors import MissingFmuError

NATIVE_BUILDS_AT_ONCE = 16
"""Native FMU builds in flight at once: enough that every target's compiles find work while another target
waits on zig (:func:`tcpa_fmi.fmu.native_build.zig_slot` bounds the compilers per target)."""

FMI3_SUBDIR = "fmi3"
"""Folder of the native FMI 3.0 FMUs under a build folder."""


class BuildOptionError(ValueError):
    """A combination of build options that names no FMU to build (``--flavor python --fmi 3``)."""


def register(sub) -> None:
    p = sub.add_parser("build", help="build the FMUs (into fmus/build/ in a checkout, the user cache when installed)")
    p.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    p.add_argument("--dest", type=Path, default=default_fmu_dir(),
                   help="output folder (default: %(default)s; the native FMI 3.0 FMUs go to DEST/fmi3, "
                        "the pythonfmu flavor to DEST/python)")
    p.add_argument("--preset", help="preset name or .toml file whose tables override the thesis start values")
    add_flavor(p, allow_all=True)
    p.add_argument("--fmi", choices=["2", "3", "all"], default="all",
                   help="FMI version: 2.0, 3.0 (native flavor only) or both (default: %(default)s)")
    p.set_defaults(execute=execute)


def fmi3_dir(dest: Path) -> Path:
    """Folder of the native FMI 3.0 FMUs under the build folder ``dest``."""
    return Path(dest) / FMI3_SUBDIR


def targets(flavors: tuple[str, ...], fmi_versions: tuple[int, ...]) -> list[tuple[str, int]]:
    """The (flavor, FMI version) pairs to build; the pythonfmu flavor exists as FMI 2.0 only.

    Raises
    ------
    BuildOptionError
        If no pair remains (pythonfmu asked for as FMI 3.0 only).
    """
    pairs = [(flavor, version) for flavor in flavors for version in fmi_versions
             if not (flavor == "python" and version == 3)]
    if not pairs:
        raise BuildOptionError("the pythonfmu flavor is FMI 2.0 only: --flavor python needs --fmi 2 or all")
    return pairs


def build_all(dest: Path, names: list[str] | None = None, preset: str | None = None, console: Console | None = None,
              flavors: tuple[str, ...] = ("native", "python"), fmi_versions: tuple[int, ...] = (2,)):
    """Build the named FMUs (all if None) in each flavor and FMI version.

    Native FMI 2.0 into ``dest``, native FMI 3.0 into ``dest/fmi3``, pythonfmu (FMI 2.0) into
    ``dest/python``.  The default is what the scenarios run on (FMI 2.0); the ``build`` command
    asks for both versions unless told ``--fmi``.  Returns the paths of the built FMUs.
    """
    from functools import partial

    from tcpa_fmi.fmu.build import build_fmu, build_native, flavor_dir, fmu_sources

    builders = {("native", 2): (build_native, flavor_dir(dest, "native")),
                ("native", 3): (partial(build_native, fmi_version=3), fmi3_dir(dest)),
                ("python", 2): (build_fmu, flavor_dir(dest, "python"))}
    pairs = targets(flavors, fmi_versions)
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
    console = console or Console(stderr=True)

    def build(job: tuple[Path, str, int]) -> Path:
        source, flavor, version = job
        builder, folder = builders[flavor, version]
        return builder(source, folder, preset)

    built = {}
    with console.status("building FMUs") as status, \
            ThreadPoolExecutor(max_workers=NATIVE_BUILDS_AT_ONCE) as pool:
        # the native builds run in the pool (each waits on its zig processes); the pythonfmu builds, which
        # import their slave scripts and so are not thread-safe, run here in the meantime
        native = {job: pool.submit(build, job) for job in jobs if job[1] == "native"}
        try:
            for job in jobs:
                if job not in native:
                    status.update(f"building {job[0].name} ({job[1]}, FMI {job[2]}.0)")
                    built[job] = build(job)
                    console.print(f"built {built[job]}")
            status.update("building the native FMUs")
            for job, future in native.items():
                built[job] = future.result()
                console.print(f"built {built[job]}")
        except BaseException:
            pool.shutdown(cancel_futures=True)  # the builds not started yet; those running end their compile
            raise
    return [built[job] for job in jobs]


def execute(args: argparse.Namespace) -> int:
    fmi_versions = (2, 3) if args.fmi == "all" else (int(args.fmi),)
    try:
        pairs = targets(tuple(flavors_of(args)), fmi_versions)
    except BuildOptionError as error:
        Console(stderr=True).print(f"[red]error:[/red] {error}")
        return 2
    build_all(args.dest, args.names, args.preset, flavors=tuple(dict.fromkeys(f for f, _ in pairs)),
              fmi_versions=fmi_versions)
    return 0
