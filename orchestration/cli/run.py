"""``tcpa-fmi run SCENARIO``: co-simulate one scenario and write its results."""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from orchestration.cli.paths import FMU_BUILD, RESULTS, add_flavor, fmu_folder
from orchestration.report import write_report
from orchestration.runner import ScenarioRun, run_scenario
from orchestration.errors import ScenarioError
from orchestration.scenario import Scenario, load_scenario


def register(sub) -> None:
    p = sub.add_parser("run", help="co-simulate one scenario")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    add_common(p)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="COMPONENT.PARAM=VALUE",
                   help="override a parameter of every case (repeatable)")
    p.add_argument("--preset", dest="presets", action="append", default=[], metavar="[COMPONENT=]PRESET",
                   help="take a component's start values from a preset name or .toml (default component: plant)")
    p.set_defaults(execute=execute)


def add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder (default: %(default)s)")
    p.add_argument("--fmu-dir", type=Path, default=FMU_BUILD, help="built FMUs (default: %(default)s)")
    add_flavor(p)


def parse_override(text: str) -> tuple[str, Any]:
    """``"controller.Kp=40"`` -> ``("controller.Kp", 40.0)``; values are TOML literals or bare strings."""
    from orchestration.errors import ScenarioError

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


def run_with_progress(scenarios: list[Scenario], fmu_dir: Path, out: Path, overrides=None, presets=None,
                      console: Console | None = None) -> list[ScenarioRun]:
    """Run scenarios one after the other with a progress bar over their cases."""
    from orchestration.fra import run_fra_scenario
    from orchestration.identification_run import identify_scenario_run

    console = console or Console(stderr=True)
    runs = []
    total = sum(len(s.fra.conditions) * len(s.fra.frequencies) if s.fra else len(s.cases()) for s in scenarios)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console) as progress:
        task = progress.add_task("co-simulating", total=total)
        for scenario in scenarios:
            progress.update(task, description=scenario.id)
            if scenario.fra is not None:
                if overrides or presets:
                    raise ScenarioError(scenario.path, "fra", scenario.id, "--set and --preset do not apply to an FRA")
                runs.append(run_fra_scenario(scenario, fmu_dir, out, on_point=lambda p: progress.advance(task)))
                continue
            run = run_scenario(scenario, fmu_dir, out, overrides, presets, on_case=lambda case: progress.advance(task))
            if scenario.identify is not None:
                run = identify_scenario_run(run)
            runs.append(run)
    return runs


def print_claims(runs: list[ScenarioRun], console: Console) -> None:
    for run in runs:
        for c in run.claims:
            mark = "[green]agrees[/green]" if c.agrees else "[red]differs[/red]"
            console.print(f"{run.scenario.id}: {mark}: {c.claim.thesis} -> {c.measured}")


def execute(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    overrides = dict(parse_override(o) for o in args.overrides)
    runs = run_with_progress([scenario], fmu_folder(args), args.out, overrides, parse_presets(args.presets))
    report = write_report(runs, args.out)
    console = Console()
    print_claims(runs, console)
    console.print(f"results in {runs[0].out_dir}, report {report}")
    return 0
