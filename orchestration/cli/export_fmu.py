"""``tcpa-fmi export-fmu SCENARIO -o FILE.fmu``: one case of a scenario as a single co-simulation FMU
(:func:`tcpa_fmi.orchestration.api.export_fmu`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from tcpa_fmi.orchestration.cli.options import add_fmu_dir, add_presets_and_sets, sets_and_presets


def register(sub) -> None:
    p = sub.add_parser("export-fmu", help="export one case of a scenario as one co-simulation FMU (the closed loop)",
                       description="Write one case of a scenario as a co-simulation FMU that contains its native "
                                   "component FMUs, their connections and the case's parameter values, and "
                                   "co-simulates them as `tcpa-fmi run` does (Gauss-Seidel, events included).")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.fmu", help="FMU to write")
    p.add_argument("--case", default=None, help="case name (default: the scenario's first case)")
    p.add_argument("--fmi", choices=["2", "3"], default="2",
                   help="FMI version of the loop FMU and its component FMUs (default: %(default)s)")
    p.add_argument("--input", dest="inputs", action="extend", nargs="+", default=[], metavar="COMPONENT.VARIABLE",
                   help="make a component input an input of the loop FMU (its connection is removed; components "
                        "whose outputs then only fed it are left out)")
    p.add_argument("--platform", dest="platforms", action="extend", nargs="+", default=[], metavar="PLATFORM",
                   help="binaries of the loop FMU: FMI platform folders (FMI 2.0: linux64, win64, darwin64; FMI 3.0: "
                        "x86_64-linux, x86_64-windows, x86_64-darwin, aarch64-darwin) or 'host', this machine's "
                        "(default: all of the FMI version; each is compiled once and cached)")
    add_fmu_dir(p, "build folder: FMI 2.0 FMUs in it, FMI 3.0 in its fmi3/")
    add_presets_and_sets(p)
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    result = api.export_fmu(scenario, args.output, case=args.case, fmi=int(args.fmi), inputs=args.inputs,
                            platforms=args.platforms, fmu_dir=args.fmu_dir, **sets_and_presets(args))
    plan = result.plan
    console = Console()
    console.print(f"{scenario.id}, case {plan.case}: {result.path} (FMI {result.fmi_version}.0, "
                  f"{len(plan.components)} components, binaries for {', '.join(result.platforms)})")
    console.print(f"  outputs: {', '.join(o.name for o in plan.outputs)}")
    if plan.inputs:
        console.print(f"  inputs: {', '.join(i.name for i in plan.inputs)}")
    if plan.dropped:
        console.print(f"  left out: {', '.join(plan.dropped)}")
    if plan.events:
        console.print(f"  events carried: {len(plan.events)} value(s) at t = "
                      f"{', '.join(sorted({f'{e.k * plan.step_size:g} s' for e in plan.events}))}")
    for time, signal in plan.dropped_events:
        console.print(f"  event at t = {time:g} s on {signal} left out with its component")
    return 0
