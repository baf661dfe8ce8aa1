"""``tcpa-fmi run SCENARIO``: co-simulate one scenario and write its results."""

from __future__ import annotations

import argparse
import multiprocessing
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from tcpa_fmi.orchestration.cli.paths import RESULTS, add_flavor, add_fmu_dir, fmu_folder
from tcpa_fmi.orchestration.master import LOOPS
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.scenario import Scenario, load_scenario
from tcpa_fmi.orchestration.worker_threads import share_cores

if TYPE_CHECKING:  # the runner imports matplotlib: only a command that runs imports it
    from tcpa_fmi.orchestration.runner import ScenarioRun


def register(sub) -> None:
    p = sub.add_parser("run", help="co-simulate one scenario")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    add_common(p)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="COMPONENT.PARAM=VALUE",
                   help="override a parameter of every case (repeatable)")
    p.add_argument("--preset", dest="presets", action="append", default=[], metavar="[COMPONENT=]PRESET",
                   help="take a component's start values from a preset name or .toml (default component: plant); "
                        "a case's own settings (e.g. anti_windup) still apply over it")
    p.set_defaults(execute=execute)


def add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder (default: %(default)s)")
    add_fmu_dir(p)
    add_flavor(p)
    p.add_argument("--loop", choices=LOOPS, default="native",
                   help="master loop: compiled C (built with zig cc on first use) or the Python reference "
                        "loop; the results are bit-identical (default: %(default)s)")


def parse_override(text: str) -> tuple[str, Any]:
    """``"controller.Kp=40"`` -> ``("controller.Kp", 40.0)``; values are TOML literals or bare strings."""
    from tcpa_fmi.orchestration.errors import ScenarioError

    key, sep, raw = text.partition("=")
    if not sep or key.count(".") != 1 or not raw:
        raise ScenarioError("--set", "--set", text, "must be COMPONENT.PARAM=VALUE")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, float(value) if isinstance(value, int) and not isinstance(value, bool) else value


def parse_presets(items: list[str]) -> dict[str, str]:
    """``["plant=my.toml"]`` or ``["my.toml"]`` -> {component: preset}."""
    out = {}
    for item in items:
        component, sep, preset = item.partition("=")
        out[component if sep else "plant"] = preset if sep else item
    return out


def run_with_identification(scenario: Scenario, fmu_dir: Path, out: Path, overrides=None, presets=None,
                            loop: str = "native", on_case=None) -> ScenarioRun:
    """:func:`~tcpa_fmi.orchestration.runner.run_scenario`, then the scenario's ``[identify]`` if it has one.

    The identification's wall time is added to the run's ``timings`` as ``identify``.
    """
    from tcpa_fmi.orchestration.identification_run import identify_scenario_run
    from tcpa_fmi.orchestration.runner import run_scenario, timed

    run = run_scenario(scenario, fmu_dir, out, overrides, presets, on_case=on_case, loop=loop)
    if scenario.identify is None:
        return run
    timings = dict(run.timings)
    with timed(timings, "identify"):
        run = identify_scenario_run(run)
    return replace(run, timings=timings)


def _steps(scenario: Scenario) -> float:
    return len(scenario.cases()) * scenario.stop_time / scenario.step_size


def run_with_progress(scenarios: list[Scenario], fmu_dir: Path, out: Path, overrides=None, presets=None,
                      console: Console | None = None, loop: str = "native", jobs: int = 1) -> list[ScenarioRun]:
    """Run scenarios with a progress bar over their cases; return the runs in the order given.

    An FRA scenario runs first, over all cores by itself (:func:`~tcpa_fmi.orchestration.fra.run_fra_scenario`).
    With ``jobs > 1`` the other scenarios run in that many worker processes,
    longest first (simulation, CSVs, figures and identification of a scenario
    in one worker; the bar then advances when a scenario is complete),
    otherwise one after the other in this process.
    """
    from tcpa_fmi.orchestration.fra import run_fra_scenario

    console = console or Console(stderr=True)
    runs: dict[str, ScenarioRun] = {}
    total = sum(len(s.fra.conditions) * len(s.fra.frequencies) if s.fra else len(s.cases()) for s in scenarios)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    plain = sorted((s for s in scenarios if s.fra is None), key=_steps, reverse=True)
    with Progress(*columns, console=console) as progress:
        task = progress.add_task("co-simulating", total=total)
        for scenario in scenarios:
            if scenario.fra is not None:
                if overrides or presets:
                    raise ScenarioError(scenario.path, "fra", scenario.id, "--set and --preset do not apply to an FRA")
                progress.update(task, description=scenario.id)
                runs[scenario.id] = run_fra_scenario(scenario, fmu_dir, out, on_point=lambda p: progress.advance(task),
                                                     loop=loop)
        if jobs > 1 and len(plain) > 1:
            progress.update(task, description=f"{len(plain)} scenarios in {min(jobs, len(plain))} processes")
            context = multiprocessing.get_context("spawn")
            workers = min(jobs, len(plain))
            with ProcessPoolExecutor(workers, mp_context=context, initializer=share_cores,
                                     initargs=(workers,)) as pool:
                futures = {pool.submit(run_with_identification, s, fmu_dir, out, overrides, presets, loop): s
                           for s in plain}
                for future in as_completed(futures):
                    run = future.result()
                    runs[run.scenario.id] = run
                    progress.advance(task, len(futures[future].cases()))
        else:
            for scenario in plain:
                progress.update(task, description=scenario.id)
                runs[scenario.id] = run_with_identification(scenario, fmu_dir, out, overrides, presets, loop,
                                                            on_case=lambda case: progress.advance(task))
    return [runs[s.id] for s in scenarios]


def print_claims(runs: list[ScenarioRun], console: Console) -> None:
    for run in runs:
        for c in run.claims:
            mark = {"agrees": "[green]agrees[/green]", "differs": "[red]differs[/red]"}.get(c.status, c.status)
            console.print(f"{run.scenario.id}: {mark}: {c.claim.thesis} -> {c.measured}")


def warn_mismatch(scenario: Scenario, presets: dict[str, str], overrides: dict[str, Any]) -> None:
    """Print one warning per controller designed for another plant (:mod:`tcpa_fmi.orchestration.controller_design.mismatch`)."""
    from tcpa_fmi.orchestration.controller_design.mismatch import mismatch_warnings

    for text in mismatch_warnings(scenario, presets, overrides):
        Console(stderr=True).print(f"[yellow]warning[/yellow]: {text}", highlight=False)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration.scenario import resolve_scaled_events

    scenario = load_scenario(args.scenario)
    overrides = dict(parse_override(o) for o in args.overrides)
    presets = parse_presets(args.presets)
    scenario = resolve_scaled_events(scenario, presets, overrides)  # relative events follow the run's plant
    warn_mismatch(scenario, presets, overrides)
    runs = run_with_progress([scenario], fmu_folder(args), args.out, overrides, presets,
                             loop=args.loop)
    from tcpa_fmi.orchestration.report import write_report

    report = write_report(runs, args.out)
    console = Console()
    print_claims(runs, console)
    console.print(f"results in {runs[0].out_dir}, report {report}")
    return 0
