"""``tcpa-fmi reproduce``: build the FMUs, run every thesis scenario, write the report, say where the time went
(:func:`tcpa_fmi.orchestration.api.reproduce`)."""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING

from rich import box
from rich.console import Console
from rich.table import Table

from tcpa_fmi.orchestration.cli.run import add_common, print_claims, progress_bar

if TYPE_CHECKING:  # the runner imports matplotlib: only a command that runs imports it
    from tcpa_fmi.orchestration.runner import ScenarioRun

COLUMNS = {"simulate": ("simulate",), "identify": ("identify",), "CSV": ("write CSV",), "figures": ("figures",),
           "other": ("load FMUs", "metrics")}
"""Columns of the timing table and the phases of :attr:`ScenarioRun.timings` each sums."""


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="build the FMUs and reproduce every thesis scenario")
    add_common(p)
    p.add_argument("--no-build", action="store_true", help="use the FMUs already in --fmu-dir")
    p.add_argument("--only", nargs="*", help="scenario ids to run (default: all)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                   help="worker processes for the scenarios and the FRA's runs, in one pool "
                        "(default: the cores, %(default)s)")
    p.set_defaults(execute=execute)


def timing_table(runs: list[ScenarioRun], build: float | None, report: float, total: float) -> Table:
    """Wall time [s] per scenario and phase, the totals and each phase's share of their sum.

    ``other`` is loading the FMUs plus metrics and claims; the FRA's ``simulate``
    is the sum of its runs' wall times in the workers (with ``--jobs 1``, its own
    worker pool's wall time).
    """
    def cell(run: ScenarioRun, column: str) -> float:
        return sum(run.timings.get(phase, 0.0) for phase in COLUMNS[column])

    columns = [c for c in COLUMNS if any(cell(r, c) for r in runs)]
    table = Table(title="where the time went [s]", title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("scenario", no_wrap=True)
    for column in columns:
        table.add_column(column, justify="right")
    table.add_column("total", justify="right")
    for run in runs:
        table.add_row(run.scenario.id, *(f"{cell(run, c):.2f}" for c in columns), f"{sum(run.timings.values()):.2f}")
    sums = {c: sum(cell(r, c) for r in runs) for c in columns}
    table.add_section()
    table.add_row("all", *(f"{sums[c]:.2f}" for c in columns), f"{sum(sums.values()):.2f}")
    table.add_row("share", *(f"{100 * sums[c] / sum(sums.values()):.0f} %" for c in columns), "100 %")
    built = f"build FMUs {build:.1f} s, " if build is not None else ""
    table.caption = (f"{built}report {report:.2f} s, whole run {total:.1f} s wall (scenarios in parallel "
                     f"processes overlap: their sum may exceed it)")
    table.caption_justify = "left"
    return table


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario

    console = Console()
    total = api.progress_total([load_scenario(name) for name in (args.only or available_scenarios())])
    progress = progress_bar()
    task = progress.add_task("co-simulating" if args.jobs <= 1 else f"scenarios in {args.jobs} processes",
                             total=total)
    try:
        done = api.reproduce(args.out, fmu_dir=args.fmu_dir, flavor=args.flavor, fmi=args.fmi, loop=args.loop,
                             only=args.only,
                             jobs=args.jobs, build=not args.no_build,
                             on_built=lambda path: console.print(f"built {path}"),
                             on_progress=lambda n: progress.advance(task, n), before_wait=progress.start)
    finally:
        progress.stop()
    print_claims(done.runs, console)
    console.print(timing_table(done.runs, done.build_seconds, done.report_seconds, done.total_seconds))
    agreed = sum(c.agrees for r in done.runs for c in r.claims)
    console.print(f"{agreed} of {sum(len(r.claims) for r in done.runs)} thesis claims reproduced; report {done.report}")
    return 0
