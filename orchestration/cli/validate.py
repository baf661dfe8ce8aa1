"""``tcpa-fmi validate`` and ``tcpa-fmi references``: FMU and scenario outputs against committed references."""

from __future__ import annotations

import argparse

from rich.console import Console

from tcpa_fmi.orchestration.cli.paths import add_flavor, add_fmu_dir, flavors_of, fmu_folder, fmu_sources_dir
from tcpa_fmi.orchestration.errors import MissingFmuError
from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario

FRA_NOT_REPLAYED = "a frequency response sweep (about 20 million steps): its properties are tested, its result not replayed"


def register(sub) -> None:
    p = sub.add_parser("validate", help="check every FMU and replay the reference cases and scenarios")
    add_fmu_dir(p)
    p.add_argument("--scenario", dest="scenarios", nargs="*", help="scenarios to replay (default: all)")
    p.add_argument("--no-scenarios", action="store_true", help="check the FMUs only")
    p.add_argument("--fmu", dest="fmus", nargs="+", metavar="NAME", help="FMUs to check (default: all)")
    add_flavor(p, allow_all=True)
    p.set_defaults(execute=execute_validate)
    r = sub.add_parser("references", help="regenerate the committed reference results (after a deliberate change)")
    add_fmu_dir(r)
    r.add_argument("--scenario", dest="scenarios", nargs="*", help="scenarios to write (default: all)")
    r.add_argument("--no-scenarios", action="store_true", help="only the per-FMU reference cases")
    add_flavor(r)
    r.set_defaults(execute=execute_references)


def _requested(args) -> list[str]:
    return [] if args.no_scenarios else (args.scenarios or available_scenarios())


def _replayed(args) -> list[str]:
    return [n for n in _requested(args) if load_scenario(n).fra is None]


def execute_validate(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration.validation import check_fmu, check_scenario, fmu_names

    console = Console()
    problems = []
    sources = fmu_sources_dir()
    names = fmu_names(sources)
    unknown = sorted(set(args.fmus or []) - set(names))
    if unknown:
        raise MissingFmuError(f"--fmu: no FMU source named {', '.join(unknown)} (known: {', '.join(names)})")
    names = [n for n in names if not args.fmus or n in args.fmus]
    flavors = flavors_of(args)
    scenarios = _replayed(args)
    with console.status("validating") as status:
        for flavor in flavors:
            folder = fmu_folder(args, flavor)
            for name in names:
                status.update(f"FMU {name} ({flavor})")
                problems += [f"[{flavor}] {p}" for p in check_fmu(name, folder / f"{name}.fmu", sources / name)]
            for scenario_id in scenarios:
                status.update(f"scenario {scenario_id} ({flavor})")
                problems += [f"[{flavor}] {p}" for p in check_scenario(load_scenario(scenario_id), folder)]
    for problem in problems:
        console.print(f"[red]problem[/red] {problem}", highlight=False)
    for name in sorted(set(_requested(args)) - set(scenarios)):
        console.print(f"not replayed: {name} ({FRA_NOT_REPLAYED})")
    if args.no_scenarios:
        console.print("not replayed: every scenario (--no-scenarios)")
    console.print(f"checked {len(names)} FMUs and {len(scenarios)} scenarios in {' and '.join(flavors)} flavor: "
                  f"{len(problems)} problem(s)")
    return 1 if problems else 0


def execute_references(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration.validation import write_fmu_reference, write_scenario_reference, fmu_names

    console = Console()
    sources = fmu_sources_dir()
    for name in fmu_names(sources):
        for path in write_fmu_reference(name, fmu_folder(args) / f"{name}.fmu", sources / name):
            console.print(f"wrote {path}")
    for scenario_id in _replayed(args):
        paths = write_scenario_reference(load_scenario(scenario_id), fmu_folder(args))
        console.print(f"wrote {len(paths)} reference results of {scenario_id}")
    return 0
