"""``tcpa-fmi list``: the scenarios and FMUs."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

from tcpa_fmi.orchestration.cli.paths import add_fmu_dir, fmu_sources_dir
from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario


def register(sub) -> None:
    p = sub.add_parser("list", help="list the scenarios and FMUs, and where the FMUs are built")
    add_fmu_dir(p)
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.fmu.build import fmu_sources

    console = Console()
    table = Table(title="scenarios")
    for col in ("id", "thesis", "cases", "title"):
        table.add_column(col)
    for name in available_scenarios():
        s = load_scenario(name)
        table.add_row(s.id, s.thesis, str(len(s.cases())), s.title)
    console.print(table)
    build = args.fmu_dir
    sources = fmu_sources_dir()
    folders = {"native FMI 2.0": build, "native FMI 3.0": build / "fmi3", "pythonfmu": build / "python"}
    fmus = Table(title=f"FMUs (built in {build})")
    fmus.add_column("name")
    for column in folders:
        fmus.add_column(column)
    for source in fmu_sources(sources) if sources.is_dir() else []:
        fmus.add_row(source.name, *("yes" if (folder / f"{source.name}.fmu").is_file() else "no"
                                    for folder in folders.values()))
    console.print(fmus)
    console.print(f"FMU sources: {sources}\nbuilt FMUs:  {build}\ncompiled C loops: {', '.join(map(str, loop_caches()))}")
    return 0


def loop_caches() -> list[str]:
    """Folders the native master loop's and the loop FMU's compiled libraries are cached in, first choice first."""
    from tcpa_fmi.orchestration.export_fmu.build import cache_dirs as export_dirs
    from tcpa_fmi.orchestration.native_loop.build import cache_dirs as loop_dirs

    return [*loop_dirs(), *export_dirs()]
