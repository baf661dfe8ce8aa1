"""``tcpa-fmi sweep SCENARIO --vary COMPONENT.PARAM=DIST --samples N``: a Monte Carlo robustness sweep on Dask
(:func:`tcpa_fmi.orchestration.api.sweep`)."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)
from rich.text import Text

from tcpa_fmi.locations import RESULTS
from tcpa_fmi.orchestration.cli.options import add_flavor, add_fmu_dir, add_presets_and_sets, sets_and_presets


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
    p.add_argument("--workers", type=int, metavar="K", help="worker processes of the LocalCluster (default: the "
                   "cores; 1: in this process, without dask)")
    p.add_argument("--out", type=Path, default=RESULTS, help="results root (default: %(default)s); "
                   "the sweep writes OUT/<scenario>-sweep/")
    p.add_argument("--resume", action="store_true", help="keep the batches an interrupted run of the same sweep "
                   "completed and run the rest")
    p.add_argument("--csv", action=argparse.BooleanOptionalAction, default=None,
                   help="write samples.csv beside samples.parquet (default: for sweeps of up to 10,000 runs)")
    add_fmu_dir(p)
    add_flavor(p)
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of this project's FMUs: 3 runs the native FMI 3.0 FMUs (--fmu-dir/fmi3); an "
                        "FMU file a scenario names runs in its own version (default: %(default)s)")
    add_presets_and_sets(p)
    p.set_defaults(execute=execute)


class RateColumn(ProgressColumn):
    """Samples per second over the bar's recent updates (rich's speed estimate)."""

    def render(self, task) -> Text:
        return Text("" if task.speed is None else f"{task.speed:,.0f} samples/s", style="progress.data.speed")


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.sweeps.execution import default_workers

    if args.scheduler:
        where = f"the cluster at {args.scheduler}"
    elif args.workers == 1:
        where = "this process"
    else:
        where = f"a LocalCluster of {args.workers or default_workers()} worker processes"
    if not args.verbose:
        # the LocalCluster is this command's own: its scheduler's messages (workers lost on Ctrl-C, which
        # reaches them too) stay off the terminal; a failure that matters reaches the sweep as an exception.
        # With --scheduler only the client's warnings are shown.
        for name in ("distributed", "asyncio"):
            logging.getLogger(name).setLevel(logging.WARNING if args.scheduler else logging.CRITICAL)
    # a LocalCluster's workers share this terminal: the FMU messages of failed samples go to samples.csv only
    quiet = None if args.verbose or args.scheduler else logging.CRITICAL
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("samples"),
               RateColumn(), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    started = time.perf_counter()
    progress = Progress(*columns, console=Console(stderr=True))
    task = progress.add_task(f"{Path(args.scenario).stem} sweep", total=args.samples)

    def show(done: int, total: int) -> None:  # the bar appears once the sweep is checked and planned
        progress.start()
        progress.update(task, completed=done, total=total)

    try:
        result = api.sweep(args.scenario, args.vary, args.samples, seed=args.seed, cases=args.cases,
                           flavor=args.flavor, out=args.out, workers=args.workers, scheduler=args.scheduler,
                           resume=args.resume, fmu_dir=args.fmu_dir, progress=show, worker_log_level=quiet,
                           csv=args.csv, fmi=args.fmi, **sets_and_presets(args))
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
            low, high = c["ci95"]
            out.print(f"claim holds in {c['holds']} of {c['evaluated']} samples ({100 * c['fraction']:.1f} %, "
                      f"95 % Clopper-Pearson {100 * low:.1f}-{100 * high:.1f} %){note}: {c['thesis']}")
    tables = "samples.parquet, samples.csv" if result.csv else "samples.parquet"
    out.print(f"results in {result.out_dir}: {tables}, summary.json, summary.md, {len(result.figures)} figures")
    return 0
