"""``tcpa-fmi export-ssp SCENARIO -o FILE.ssp``: one case of a scenario as an SSP 1.0 package
(:func:`tcpa_fmi.orchestration.api.export_ssp`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from tcpa_fmi.orchestration.cli.options import add_flavor, add_fmu_dir, add_presets_and_sets, sets_and_presets


def register(sub) -> None:
    p = sub.add_parser("export-ssp", help="export one case of a scenario as an SSP 1.0 package (.ssp)")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.ssp", help="package to write")
    p.add_argument("--case", default=None, help="case name (default: the scenario's first case)")
    add_presets_and_sets(p)
    add_fmu_dir(p)
    add_flavor(p)
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api

    done = api.export_ssp(args.scenario, args.output, case=args.case, flavor=args.flavor, fmu_dir=args.fmu_dir,
                          **sets_and_presets(args))
    Console().print(f"{done.scenario.id}, case {done.case.name}: {done.path}")
    return 0
