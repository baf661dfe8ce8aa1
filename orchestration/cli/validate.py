"""``tcpa-fmi validate`` and ``tcpa-fmi references``: FMU and scenario outputs against committed references
(:func:`tcpa_fmi.orchestration.api.validate`, :func:`~tcpa_fmi.orchestration.api.references`)."""

from __future__ import annotations

import argparse

from rich.console import Console

from tcpa_fmi.orchestration.cli.options import add_flavor, add_fmu_dir
from tcpa_fmi.orchestration.cli.fmu_file import add_fmu_file_arguments, execute_fmu_file


def register(sub) -> None:
    p = sub.add_parser("validate", help="check every FMU and replay the reference cases and scenarios")
    add_fmu_dir(p)
    p.add_argument("--scenario", dest="scenarios", nargs="*", help="scenarios to replay (default: all)")
    p.add_argument("--no-scenarios", action="store_true", help="check the FMUs only")
    p.add_argument("--fmu", dest="fmus", nargs="+", metavar="NAME", help="FMUs to check (default: all)")
    add_flavor(p, allow_all=True)
    add_fmu_file_arguments(p)
    p.set_defaults(execute=execute_validate)
    r = sub.add_parser("references", help="regenerate the committed reference results (after a deliberate change)")
    add_fmu_dir(r)
    r.add_argument("--scenario", dest="scenarios", nargs="*", help="scenarios to write (default: all)")
    r.add_argument("--no-scenarios", action="store_true", help="only the per-FMU reference cases")
    add_flavor(r)
    r.set_defaults(execute=execute_references)


def execute_validate(args: argparse.Namespace) -> int:
    if args.fmu_file:
        return execute_fmu_file(args)
    from tcpa_fmi.orchestration import api

    console = Console()
    with console.status("validating") as status:
        found = api.validate(args.fmu_dir, flavor=args.flavor, scenarios=args.scenarios,
                             no_scenarios=args.no_scenarios, fmus=args.fmus, on_status=status.update)
    for problem in found.problems:
        console.print(f"[red]problem[/red] {problem}", highlight=False)
    for name in found.not_replayed:
        console.print(f"not replayed: {name} ({api.FRA_NOT_REPLAYED})")
    if args.no_scenarios:
        console.print("not replayed: every scenario (--no-scenarios)")
    console.print(f"checked {len(found.fmus)} FMUs and {len(found.scenarios)} scenarios in "
                  f"{' and '.join(found.flavors)} flavor: {len(found.problems)} problem(s)")
    return 1 if found.problems else 0


def execute_references(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.scenario import available_scenarios

    console = Console()
    scenarios = set(available_scenarios())
    for name, paths in api.references(args.fmu_dir, flavor=args.flavor, scenarios=args.scenarios,
                                      no_scenarios=args.no_scenarios).items():
        if name in scenarios:
            console.print(f"wrote {len(paths)} reference results of {name}")
        else:
            for path in paths:
                console.print(f"wrote {path}")
    return 0
