"""``tcpa-fmi pil SCENARIO --component controller --target cortex-m7``: processor-in-the-loop on an emulated board
(:func:`tcpa_fmi.orchestration.deploy.pil.pil`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from tcpa_fmi.locations import RESULTS
from tcpa_fmi.orchestration.cli.options import add_fmu_dir, add_presets_and_sets, sets_and_presets


def register(sub) -> None:
    p = sub.add_parser("pil", help="processor-in-the-loop: one component on an emulated Cortex-M board (QEMU)")
    p.add_argument("scenario", help="scenario id (see `tcpa-fmi list`) or path of a scenario .toml")
    p.add_argument("--component", default="controller",
                   help="the component on the board (its FMU deployable; default: %(default)s)")
    p.add_argument("--target", choices=("cortex-m7", "cortex-m4f"), required=True,
                   help="the board: cortex-m7 (QEMU mps2-an500) or cortex-m4f (mps2-an386)")
    p.add_argument("--case", dest="cases", action="append", metavar="NAME",
                   help="a case to run (repeatable; default: every case)")
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder (default: %(default)s)")
    p.add_argument("--stop-time", type=float, help="[s] a shorter horizon than the scenario's")
    p.add_argument("--timeout", type=float, default=5.0,
                   help="[s] the board's answer to each frame must come within it (default: %(default)s)")
    add_fmu_dir(p, help="the host's built native FMUs")
    add_presets_and_sets(p)
    p.add_argument("--realtime", action="store_true",
                   help="pace the loop to the wall clock on absolute deadlines and report each point's lateness")
    p.add_argument("--rtf", type=float, default=1.0, metavar="F",
                   help="with --realtime: simulated seconds per wall second (default: %(default)s)")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration.deploy.pil import pil

    done = pil(args.scenario, args.component, args.target, cases=args.cases, out=args.out, fmu_dir=args.fmu_dir,
               stop_time=args.stop_time, timeout=args.timeout, realtime=args.realtime, rtf=args.rtf,
               **sets_and_presets(args))
    print(f"{done.scenario.id}: {done.component} on {args.target}; round trip per step [ms]:")
    print("| case | steps | median | p99 | max | steps/s |")
    print("|---|---|---|---|---|---|")
    for c in done.cases:
        t = c.round_trips
        print(f"| {c.case} | {t['steps']} | {1e3 * t['median']:.3f} | {1e3 * t['p99']:.3f} | {1e3 * t['max']:.3f} "
              f"| {c.steps_per_second:.0f} |")
    if args.realtime:
        print(f"paced at rtf {args.rtf:g}; lateness of each point's start [ms]:")
        print("| case | points | p50 | p99 | max | overruns (> 1 step) |")
        print("|---|---|---|---|---|---|")
        for c in done.cases:
            late = c.lateness
            print(f"| {c.case} | {late['points']} | {1e3 * late['p50']:.3f} | {1e3 * late['p99']:.3f} "
                  f"| {1e3 * late['max']:.3f} | {late['overruns']} |")
    print(f"results in {done.out_dir}")
    return 0
