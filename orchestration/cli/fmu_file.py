"""``tcpa-fmi validate --fmu-file X.fmu``: the options and the printout of :func:`tcpa_fmi.orchestration.fmu_check.validate_fmu_file`."""

from __future__ import annotations

import argparse


def add_fmu_file_arguments(p: argparse.ArgumentParser) -> None:
    """The ``--fmu-file`` options of ``tcpa-fmi validate``."""
    g = p.add_argument_group("any FMU (FMI Cross-Check layout: X_ref.csv, X_in.csv, X_ref.opt beside X.fmu)")
    g.add_argument("--fmu-file", metavar="X.fmu", help="check, simulate and compare this FMU file instead")
    g.add_argument("--reference", metavar="REF.csv", help="reference signals (default: X_ref.csv beside the FMU)")
    g.add_argument("--input", metavar="IN.csv", help="input signals (default: X_in.csv beside the FMU)")
    g.add_argument("--options", metavar="REF.opt",
                   help="StartTime, StopTime, StepSize, RelTol (default: X_ref.opt, else the DefaultExperiment)")
    g.add_argument("--interface", choices=("cs", "me"), help="default: co-simulation where the FMU has it")
    g.add_argument("--tolerance", type=float, metavar="T",
                   help="band half-height as a fraction of each signal's range (default: FMPy's band, 0.1)")
    g.add_argument("--junit", metavar="FILE.xml", help="write a JUnit XML report (one test case per signal)")


def execute_fmu_file(args: argparse.Namespace) -> int:
    """Run :func:`validate_fmu_file` on ``args.fmu_file`` and print what it found; 1 if a check failed."""
    from rich.console import Console

    from tcpa_fmi.orchestration.fmu_check import validate_fmu_file

    console = Console()
    report = validate_fmu_file(args.fmu_file, reference=args.reference, input=args.input, options=args.options,
                               interface=args.interface, tolerance=args.tolerance, junit=args.junit)
    for note in report.notes:
        console.print(f"note: {note}", highlight=False, soft_wrap=True)
    for problem in report.problems:
        console.print(f"[red]problem[/red] {problem}", highlight=False, soft_wrap=True)
    band = "FMPy's default band" if args.tolerance is None else f"a band of {args.tolerance:g} of each range"
    console.print(f"{report.fmu.name} ({report.interface}): {len(report.signals)} signal(s) compared within {band}: "
                  f"{len(report.problems)} problem(s)", highlight=False, soft_wrap=True)
    if args.junit:
        console.print(f"wrote {args.junit}", highlight=False, soft_wrap=True)
    return 1 if report.problems else 0
