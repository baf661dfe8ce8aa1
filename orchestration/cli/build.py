"""``tcpa-fmi build``: build every FMU of ``fmus/`` into ``fmus/build/``."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from orchestration.cli.paths import FMU_BUILD, FMU_SOURCES
from orchestration.errors import MissingFmuError


def register(sub) -> None:
    p = sub.add_parser("build", help="build the FMUs into fmus/build/")
    p.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    p.add_argument("--dest", type=Path, default=FMU_BUILD, help="output folder (default: %(default)s)")
    p.add_argument("--preset", help="preset name or .toml file whose tables override the thesis start values")
    p.set_defaults(execute=execute)


def build_all(dest: Path, names: list[str] | None = None, preset: str | None = None, console: Console | None = None):
    """Build the named FMUs (all if None) into ``dest``; return their paths."""
    from tcpa_fmi.fmu.build import build_fmu, fmu_sources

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
            status.update(f"building {source.name}")
            built.append(build_fmu(source, dest, preset))
            console.print(f"built {built[-1]}")
    return built


def execute(args: argparse.Namespace) -> int:
    build_all(args.dest, args.names, args.preset)
    return 0
