"""``tcpa-fmi list``: the scenarios and FMUs (:func:`tcpa_fmi.orchestration.api.listing`)."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

from tcpa_fmi.orchestration.cli.options import add_fmu_dir


def register(sub) -> None:
    p = sub.add_parser("list", help="list the scenarios and FMUs, and where the FMUs are built")
    add_fmu_dir(p)
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api

    found = api.listing(args.fmu_dir)
    console = Console()
    table = Table(title="scenarios")
    for col in ("id", "thesis", "cases", "title"):
        table.add_column(col)
    for s in found.scenarios:
        table.add_row(s.id, s.thesis, str(len(s.cases())), s.title)
    console.print(table)
    fmus = Table(title=f"FMUs (built in {found.build})")
    fmus.add_column("name")
    columns = next(iter(found.fmus.values()), {})
    for column in columns:
        fmus.add_column(column)
    for name, built in found.fmus.items():
        fmus.add_row(name, *("yes" if built[column] else "no" for column in columns))
    console.print(fmus)
    console.print(f"FMU sources: {found.sources}\nbuilt FMUs:  {found.build}\n"
                  f"compiled C loops: {', '.join(map(str, found.loop_caches))}")
    return 0
