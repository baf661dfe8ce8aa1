"""``tcpa-fmi build``: build every FMU of ``fmus/`` into ``fmus/build/``."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from orchestration.cli.paths import FMU_BUILD, FMU_SOURCES, add_flavor, flavors_of
from orchestration.errors import MissingFmuError


def register(sub) -> None:
    p = sub.add_parser("build", help="build the FMUs into fmus/build/")
    p.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    p.add_argument("--dest", type=Path, default=FMU_BUILD,
                   help="output folder (default: %(default)s; the pythonfmu flavor goes to DEST/python)")
    p.add_argument("--preset", help="preset name or .toml file whose tables override the thesis start values")
    add_flavor(p, allow_all=True)
    p.set_defaults(execute=execute)


def build_all(dest: Path, names: list[str] | None = None, preset: str | None = None, console: Console | None = None,
              flavors: tuple[str, ...] = ("native", "python")):
    """Build the named FMUs (all if None) in each flavor: native into ``dest``, pythonfmu into ``dest/python``.

    Returns the paths of the built FMUs.
    """
    from tcpa_fmi.fmu.build import build_fmu, build_native, flavor_dir, fmu_sources

    builders = {"native": build_native, "python": build_fmu}
    if not FMU_SOURCES.is_dir():
        raise MissingFmuError(f"FMU sources not found at {FMU_SOURCES}: build from a source checkout")
    sources = fmu_sources(FMU_SOURCES)
    known = {s.name for s in sources}
    unknown = sorted(set(names or []) - known)
    if unknown:
        raise MissingFmuError(f"no FMU source named {', '.join(unknown)} (known: {', '.join(sorted(known))})")
    built = []
    console = console or Console(stderr=True)
    with console.status("building FMUs") as status:
        for source in sources:
            if names and source.name not in names:
                continue
            for flavor in flavors:
                status.update(f"building {source.name} ({flavor})")
                built.append(builders[flavor](source, flavor_dir(dest, flavor), preset))
                console.print(f"built {built[-1]}")
    return built


def execute(args: argparse.Namespace) -> int:
    build_all(args.dest, args.names, args.preset, flavors=tuple(flavors_of(args)))
    return 0
