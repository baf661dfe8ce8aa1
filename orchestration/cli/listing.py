"""``tcpa-fmi list``: the scenarios and FMUs."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

from orchestration.cli.paths import FMU_BUILD, FMU_SOURCES
from orchestration.scenario import available_scenarios, load_scenario


def register(sub) -> None:
    p = sub.add_parser("list", help="list the scenarios and FMUs")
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
    folders = {"native FMI 2.0": FMU_BUILD, "native FMI 3.0": FMU_BUILD / "fmi3", "pythonfmu": FMU_BUILD / "python"}
    fmus = Table(title=f"FMUs (built in {FMU_BUILD})")
    fmus.add_column("name")
    for column in folders:
        fmus.add_column(column)
    for source in fmu_sources(FMU_SOURCES) if FMU_SOURCES.is_dir() else []:
        fmus.add_row(source.name, *("yes" if (folder / f"{source.name}.fmu").is_file() else "no"
                                    for folder in folders.values()))
    console.print(fmus)
    return 0
