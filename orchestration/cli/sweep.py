"""``tcpa-fmi sweep SCENARIO --vary COMPONENT.PARAM=DIST --samples N``: a Monte Carlo robustness sweep on Dask."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from tcpa_fmi.orchestration.cli.paths import RESULTS, add_flavor, add_fmu_dir, fmu_folder


def register(sub) -> None:
    p = sub.add_parser("sweep", help="Monte Carlo robustness sweep of a scenario on dask.distributed")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    p.add_argument("--vary", action="append", default=[], metavar="COMPONENT.PARAM=DIST",
                   help="vary a Real parameter; DIST is pct:P (uniform within +/- P %% of the case's value), "
                        "uniform:LO,HI or normal:MEAN,SD (repeatable)")
    p.add_argument("--samples", type=int, required=True, metavar="N", help="number of samples")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default: %(default)s); the same seed "
                   "gives the same samples and results on any number of workers")
    p.add_argument("--case", dest="cases", action="extend", nargs="+", default=[], metavar="NAME",
                   help="run only these cases (default: every case of the scenario)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the dask cluster at ADDRESS (tcp://host:port) "
                   "instead of a LocalCluster")
    p.add_argument("--workers", type=int, metavar="K", help="worker processes of the LocalCluster (default: the cores)")
    p.add_argument("--out", type=Path, default=RESULTS, help="results root (default: %(default)s); "
                   "the sweep writes OUT/<scenario>-sweep/")
    p.add_argument("--resume", action="store_true", help="keep the batches an interrupted run of the same sweep "
                   "completed and run the rest")
    add_fmu_dir(p)
    add_flavor(p)
    add_presets_and_sets(p)
    p.set_defaults(execute=execute)


def add_presets_and_sets(p: argparse.ArgumentParser) -> None:
    """``--set`` and ``--preset`` as ``tcpa-fmi run`` has them (also used by ``export-fmu``)."""
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="COMPONENT.PARAM=VALUE",
                   help="override a parameter of every case, over presets and case settings (repeatable)")
    p.add_argument("--preset", dest="presets", action="append", default=[], metavar="[COMPONENT=]PRESET",
                   help="take a component's start values from a preset name or .toml (default component: plant); "
                        "a case's own settings (e.g. anti_windup) still apply over it")


def scenario_of(args: argparse.Namespace):
    """The scenario with ``--preset``/``--set`` applied, after the design-mismatch warning."""
    from tcpa_fmi.orchestration.cli.run import parse_override, parse_presets, warn_mismatch
    from tcpa_fmi.orchestration.scenario import load_scenario
    from tcpa_fmi.orchestration.scenario_settings import scenario_with

    scenario = load_scenario(args.scenario)
    overrides = dict(parse_override(o) for o in args.overrides)
    presets = parse_presets(args.presets)
    warn_mismatch(scenario, presets, overrides)
    return scenario_with(scenario, presets, overrides)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration.sweeps import SweepOptionError, SweepSpec, on_dask, parse_varies, run_sweep
    from tcpa_fmi.orchestration.sweeps.execution import default_workers

    if args.scheduler and args.workers is not None:
        raise SweepOptionError("--workers", args.workers, "sizes the LocalCluster; with --scheduler the cluster's "
                               "own workers run the sweep")
    if args.workers is not None and args.workers < 1:
        raise SweepOptionError("--workers", args.workers, "must be at least 1")
    spec = SweepSpec(scenario_of(args), parse_varies(args.vary), args.samples, args.seed,
                     tuple(args.cases))
    where = f"the cluster at {args.scheduler}" if args.scheduler else \
        f"a LocalCluster of {args.workers or default_workers()} worker processes"
    if not args.verbose:
        # the LocalCluster is this command's own: its scheduler's messages (workers lost on Ctrl-C, which
        # reaches them too) stay off the terminal; a failure that matters reaches run_sweep as an exception.
        # With --scheduler only the client's warnings are shown.
        for name in ("distributed", "asyncio"):
            logging.getLogger(name).setLevel(logging.WARNING if args.scheduler else logging.CRITICAL)
    # a LocalCluster's workers share this terminal: the FMU messages of failed samples go to samples.csv only
    quiet = None if args.verbose or args.scheduler else logging.CRITICAL
    console = Console(stderr=True)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("samples"),
               TimeElapsedColumn(), TimeRemainingColumn())
    started = time.perf_counter()
    progress = Progress(*columns, console=console)
    task = progress.add_task(f"{spec.scenario.id} sweep", total=spec.samples)

    def show(done: int, total: int) -> None:  # the bar appears once the sweep is checked and planned
        progress.start()
        progress.update(task, completed=done)

    try:
        result = run_sweep(spec, fmu_folder(args), args.out, on_dask(args.scheduler, args.workers, quiet), args.resume,
                           progress=show)
    finally:
        progress.stop()
    elapsed = time.perf_counter() - started
    s = result.summary
    out = Console()
    out.print(f"{s['scenario']}: {s['samples']} samples x {len(s['cases'])} cases = {s['runs']} runs "
              f"({result.ran_batches} batches run now) in {elapsed:.1f} s on {where}; "
              f"{s['failed_runs']} runs failed")
    for c in s["claims"]:
        if c["fraction"] is None:
            out.print(f"claim {c.get('note', 'not evaluated')}: {c['thesis']}")
        else:
            note = f" ({c['note']})" if "note" in c else ""
            out.print(f"claim holds in {c['holds']} of {c['evaluated']} samples ({100 * c['fraction']:.1f} %){note}: "
                      f"{c['thesis']}")
    out.print(f"results in {result.out_dir}: samples.csv, summary.json, summary.md, {len(result.figures)} figures")
    return 0
