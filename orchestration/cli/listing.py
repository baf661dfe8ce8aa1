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
    fmus = Table(title="FMUs")
    fmus.add_column("name")
    fmus.add_column("built")
    for source in fmu_sources(FMU_SOURCES) if FMU_SOURCES.is_dir() else []:
        path = FMU_BUILD / f"{source.name}.fmu"
        fmus.add_row(source.name, str(path) if path.is_file() else "no")
    console.print(fmus)
    return 0
