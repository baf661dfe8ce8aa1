"""``tcpa-fmi reproduce``: build the FMUs, run every thesis scenario, write the report."""

from __future__ import annotations

import argparse

from rich.console import Console

from orchestration.cli.build import build_all
from orchestration.cli.paths import fmu_folder
from orchestration.cli.run import add_common, print_claims, run_with_progress
from orchestration.report import write_report
from orchestration.scenario import available_scenarios, load_scenario


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="build the FMUs and reproduce every thesis scenario")
    add_common(p)
    p.add_argument("--no-build", action="store_true", help="use the FMUs already in --fmu-dir")
    p.add_argument("--only", nargs="*", help="scenario ids to run (default: all)")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    console = Console()
    if not args.no_build:
        build_all(args.fmu_dir)
    scenarios = [load_scenario(name) for name in (args.only or available_scenarios())]
    runs = run_with_progress(scenarios, fmu_folder(args), args.out)
    report = write_report(runs, args.out)
    print_claims(runs, console)
    agreed = sum(c.agrees for r in runs for c in r.claims)
    console.print(f"{agreed} of {sum(len(r.claims) for r in runs)} thesis claims reproduced; report {report}")
    return 0
