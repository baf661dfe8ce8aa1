"""``tcpa-fmi run SCENARIO``: co-simulate one scenario and write its results (:func:`tcpa_fmi.orchestration.api.run`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from tcpa_fmi.errors import TcpaFmiError
from tcpa_fmi.locations import RESULTS
from tcpa_fmi.orchestration.cli.options import add_flavor, add_fmu_dir, add_presets_and_sets, sets_and_presets
from tcpa_fmi.orchestration.master import LOOPS

if TYPE_CHECKING:
    from tcpa_fmi.orchestration.runner import ScenarioRun


def register(sub) -> None:
    p = sub.add_parser("run", help="co-simulate one scenario")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`), path of a scenario .toml, or an SSP 1.0 "
                                    "package (.ssp)")
    add_common(p)
    add_presets_and_sets(p)
    ssp = p.add_argument_group("SSP packages (.ssp)")
    ssp.add_argument("--parameter-set", default=None, metavar="NAME",
                     help="on each element with a parameter set of this name, apply only its bindings of that set "
                          "(default: every binding)")
    ssp.add_argument("--stop-time", type=float, default=None, metavar="T",
                     help="stop time [s] (default: the package's DefaultExperiment)")
    ssp.add_argument("--step-size", type=float, default=None, metavar="H",
                     help="communication step [s] (SSP 1.0 has none; default: the one export-ssp wrote)")
    paced = p.add_argument_group("real-time pacing")
    paced.add_argument("--realtime", action="store_true",
                       help="pace the C loop to the wall clock (absolute deadlines) and print each case's lateness")
    paced.add_argument("--rtf", type=float, default=None, metavar="F",
                       help="with --realtime: simulated seconds per wall second (default: 1)")
    paced.add_argument("--realtime-priority", action="store_true",
                       help="with --realtime: ask for SCHED_FIFO and locked memory (a message where refused)")
    p.set_defaults(execute=execute)


def add_common(p: argparse.ArgumentParser) -> None:
    """``--out``, ``--fmu-dir``, ``--flavor``, ``--fmi`` and ``--loop`` (``run``, ``reproduce``)."""
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder (default: %(default)s)")
    add_fmu_dir(p)
    add_flavor(p)
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of this project's FMUs: 3 runs the native FMI 3.0 FMUs (--fmu-dir/fmi3); an "
                        "FMU file a scenario names runs in its own version (default: %(default)s)")
    p.add_argument("--loop", choices=LOOPS, default="native",
                   help="master loop: compiled C (built with zig cc on first use) or the Python reference "
                        "loop; the results are bit-identical (default: %(default)s)")


def progress_bar() -> Progress:
    """The progress bar of ``run`` and ``reproduce`` (on stderr)."""
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=Console(stderr=True))


def print_claims(runs: list[ScenarioRun], console: Console) -> None:
    """One line per thesis claim of each run (a ScenarioRun or a RunResult): agrees or differs."""
    for run in runs:
        for c in run.claims:
            mark = "[green]agrees[/green]" if c.agrees else "[red]differs[/red]"
            console.print(f"{run.scenario.id}: {mark}: {c.claim.thesis} -> {c.measured}")


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.scenario import load_scenario

    ssp_options = {"parameter_set": args.parameter_set, "stop_time": args.stop_time, "step_size": args.step_size}
    if args.scenario.lower().endswith(".ssp"):
        return execute_ssp(args, ssp_options)
    given = [f"--{k.replace('_', '-')}" for k, v in ssp_options.items() if v is not None]
    if given:
        raise SspOptionError(f"{' '.join(given)}: only for an SSP package (.ssp), not {args.scenario!r}")
    scenario = load_scenario(args.scenario)
    if args.realtime or args.rtf is not None or args.realtime_priority:
        return execute_realtime(args, scenario)
    with progress_bar() as progress:
        task = progress.add_task(scenario.id, total=api.progress_total([scenario]))
        result = api.run(scenario, flavor=args.flavor, out=args.out, fmu_dir=args.fmu_dir, loop=args.loop,
                         fmi=args.fmi, on_case=lambda case: progress.advance(task), **sets_and_presets(args))
    console = Console()
    print_claims([result], console)
    console.print(f"results in {result.out_dir}, report {result.files[-1]}")
    return 0


class SspOptionError(TcpaFmiError, ValueError):
    """``--parameter-set``, ``--stop-time`` or ``--step-size`` given for a scenario that is no SSP package."""


def execute_ssp(args: argparse.Namespace, ssp_options: dict) -> int:
    """``tcpa-fmi run SYSTEM.ssp``: :func:`tcpa_fmi.orchestration.api.run_ssp`."""
    from tcpa_fmi.orchestration import api

    if args.overrides or args.presets:
        raise SspOptionError(f"{args.scenario}: --set and --preset do not apply to an SSP package (its parameter "
                             "sets do: --parameter-set)")
    result = api.run_ssp(args.scenario, out=args.out, loop=args.loop, **ssp_options)
    console = Console()
    for case, values in result.metrics.items():
        console.print(f"{result.scenario.id}: {case}: " + ", ".join(f"{k} = {v:.6g}" for k, v in values.items()))
    console.print(f"{result.scenario.id}: {len(result.scenario.components)} components, "
                  f"{len(result.scenario.connections)} connections; results in {result.out_dir}")
    return 0


def execute_realtime(args: argparse.Namespace, scenario) -> int:
    """``run --realtime``: :func:`tcpa_fmi.orchestration.native_loop.realtime.run_realtime`, its lateness table."""
    from tcpa_fmi.orchestration.native_loop.realtime import RealtimeOptionError, lateness_table, run_realtime

    if not args.realtime:
        raise RealtimeOptionError("--rtf and --realtime-priority pace a run: give --realtime too")
    if args.flavor != "native" or args.loop != "native":
        raise RealtimeOptionError(f"--realtime paces the C loop over native FMUs, not --flavor {args.flavor} "
                                  f"--loop {args.loop}")
    done = run_realtime(scenario, out=args.out, fmu_dir=args.fmu_dir, rtf=1.0 if args.rtf is None else args.rtf,
                        priority=args.realtime_priority, **sets_and_presets(args))
    for message in done.scheduling.messages:
        print(f"tcpa-fmi: {message}")
    print(lateness_table(done))
    print(f"results in {done.out_dir}")
    return 0
