"""``tcpa-fmi export-ssp SCENARIO -o FILE.ssp``: one case of a scenario as an SSP 1.0 package."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from tcpa_fmi.orchestration.cli.paths import add_flavor, add_fmu_dir, fmu_folder
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.ssp import export_ssp, find_case


def register(sub) -> None:
    p = sub.add_parser("export-ssp", help="export one case of a scenario as an SSP 1.0 package (.ssp)")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.ssp", help="package to write")
    p.add_argument("--case", default=None, help="case name (default: the scenario's first case)")
    add_fmu_dir(p)
    add_flavor(p)
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    case = find_case(scenario, args.case)
    path = export_ssp(scenario, case, fmu_folder(args), args.output)
    Console().print(f"{scenario.id}, case {case.name}: {path}")
    return 0
