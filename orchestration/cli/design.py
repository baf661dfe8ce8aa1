"""``tcpa-fmi design PLANT --controller KIND``: a controller preset designed, verified (and tuned) for a plant."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from tcpa_fmi.orchestration.cli.options import add_fmu_dir
from tcpa_fmi.orchestration.errors import ScenarioError

HELP = """Design a controller for PLANT (a preset name or a .toml written by `tcpa-fmi identify`) and write
it as a controller preset (-o) that `build --preset`, `run --preset controller=FILE`, `sweep --preset` and
`export-fmu --preset` take; its [design] table records the method, the targets and the plant.  Every
design is verified: margins of the sampled loop (python-control) and step responses co-simulated with the
FMUs.  A target that is not met exits 1 and writes nothing (unless --best-effort); a plant the method
cannot use, a malformed argument or a preset missing a parameter exits 2."""


def register(sub) -> None:
    p = sub.add_parser("design", help="design, verify and tune a controller for a plant", description=HELP)
    p.add_argument("plant", help="plant preset name or .toml ([plant]; for --controller pid2dof [pid2dof] b0, a1, a0 "
                                 "or the pair's [force] and [mechanics], as ch4_2_bench)")
    p.add_argument("--controller", required=True, choices=("pi", "pi-aw", "dob", "imc", "pid2dof"))
    p.add_argument("-o", "--out", type=Path, help="controller preset to write (.toml)")
    p.add_argument("--report", type=Path, metavar="DIR", help="write DIR/design.json, design.md and figures")
    g = p.add_argument_group("targets")
    g.add_argument("--overshoot", type=float, metavar="PCT", help="max overshoot at every amplitude [%%]")
    g.add_argument("--settling-time", type=float, metavar="S", help="max 2 %% settling time [s] (sets PI poles)")
    g.add_argument("--rise-time", type=float, metavar="S", help="10-90 %% rise time [s] (sets the IMC lambda)")
    g.add_argument("--poles", metavar="P1,P2[,P3]",
                   help="closed-loop poles [1/s], written with =: --poles=-0.0779,-2.3275 or --poles=-7.42+7.42j,-7.42-7.42j,-10.5")
    g.add_argument("--bandwidth", type=float, metavar="RAD_S", help="pid2dof: wn of the poles [rad/s]")
    g.add_argument("--damping", type=float, help="pid2dof: damping ratio of the pole pair")
    g.add_argument("--crossover", type=float, metavar="RAD_S",
                   help="pi/pi-aw: gain crossover [rad/s] of a phase-margin design on the full model")
    g.add_argument("--phase-margin", type=float, default=60.0, metavar="DEG",
                   help="phase margin at --crossover [deg] (default: %(default)s)")
    g.add_argument("--ts-r", type=float, metavar="S", help="pid2dof: reference-model time constant [s]")
    g.add_argument("--tc", type=float, metavar="S", help="dob: Q-filter time constant [s] (default: chosen)")
    g.add_argument("--lambda", dest="lam", type=float, metavar="S", help="imc: lambda [s] directly")
    g.add_argument("--max-ms", type=float, help="max peak |S| (--tune default 2.0)")
    g.add_argument("--max-ks", type=float, help="max peak |K S| (--tune default: twice the untuned design's)")
    p.add_argument("--amplitudes", metavar="A1,A2,...",
                   help="step heights [%%] (default 1..6 %% when the saturation reaches them, else 6 steps up to "
                        "80 %% of the reach)")
    p.add_argument("--tune", action="store_true", help="minimise the summed ITAE on the FMU co-simulation")
    p.add_argument("--max-evaluations", type=int, metavar="N",
                   help="--tune: budget of co-simulated parameter sets (default: 90, 60 with --robust)")
    p.add_argument("--robust", action="append", default=[], metavar="COMPONENT.PARAM=DIST",
                   help="with --tune: optimise the worst case over plants drawn as `sweep --vary` draws them, "
                        "e.g. plant.a0=pct:20 (repeatable)")
    p.add_argument("--samples", type=int, default=16, help="plants drawn for --robust (default: %(default)s)")
    p.add_argument("--no-corners", action="store_true",
                   help="--robust: train on the drawn plants only, not also on the corners of the parameter box")
    p.add_argument("--validate", type=int, default=1000, metavar="M",
                   help="--robust: plants of the fresh validation draw, seed + 1 (default: %(default)s)")
    p.add_argument("--confidence", type=float, default=0.95, metavar="C",
                   help="--robust: level of the pass rates' Clopper-Pearson lower bounds (default: %(default)s)")
    p.add_argument("--pass-rate", type=float, default=0.95, metavar="P",
                   help="--robust: every target's lower bound must reach P, else exit 1 (default: %(default)s)")
    p.add_argument("--percentile", type=float, help="--robust: optimise this percentile instead of the worst case")
    p.add_argument("--seed", type=int, default=1, help="seed of the --robust draws (default: %(default)s)")
    p.add_argument("--scheduler", help="--robust: tcp://host:port of a running dask scheduler (default: LocalCluster)")
    p.add_argument("--workers", type=int, help="--robust: LocalCluster workers (default: the cores)")
    p.add_argument("--best-effort", action="store_true",
                   help="write the best design even when a target fails (marked in its [design] table)")
    p.add_argument("--no-bench", action="store_true", help="skip the virtual-bench verification")
    add_fmu_dir(p, "native FMUs")
    p.set_defaults(execute=execute)


def parse_poles(text: str | None) -> tuple[complex, ...] | None:
    """``"-1,-2"`` or ``"-7.42+7.42j,-7.42-7.42j,-10.5"`` -> complex poles."""
    if text is None:
        return None
    try:
        return tuple(complex(part.strip().replace(" ", "").replace("i", "j")) for part in text.split(","))
    except ValueError:
        raise ScenarioError("--poles", "--poles", text, "must be comma-separated numbers like -1.5 or -2+3j") from None


def parse_amplitudes(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ScenarioError("--amplitudes", "--amplitudes", text, "must be comma-separated numbers") from None
    if not values or any(not (v > 0) for v in values):
        raise ScenarioError("--amplitudes", "--amplitudes", text, "every amplitude must be > 0")
    return values


def targets_of(args: argparse.Namespace):
    from tcpa_fmi.orchestration.controller_design import Targets

    for name in ("settling_time", "rise_time", "bandwidth", "crossover", "ts_r", "tc", "lam", "max_ms", "max_ks"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise ScenarioError(f"--{name.replace('_', '-')}", f"--{name.replace('_', '-')}", value, "must be > 0")
    if args.overshoot is not None and not args.overshoot >= 0:
        raise ScenarioError("--overshoot", "--overshoot", args.overshoot, "must be >= 0")
    return Targets(overshoot_pct=args.overshoot, settling_time=args.settling_time, rise_time=args.rise_time,
                   poles=parse_poles(args.poles), bandwidth=args.bandwidth, damping=args.damping,
                   crossover=args.crossover, phase_margin=args.phase_margin, Ts_r=args.ts_r, Tc=args.tc,
                   lam=args.lam, max_ms=args.max_ms, max_ks=args.max_ks)


def print_rows(console: Console, title: str, rows) -> None:
    from tcpa_fmi.orchestration.controller_design.api import COLUMNS

    table = Table(title=title)
    for c in COLUMNS:
        table.add_column(c, justify="right")
    for r in rows:
        table.add_row(*(f"{r[c]:.4g}" for c in COLUMNS))
    console.print(table)


def _params(params) -> str:
    return ", ".join(f"{k} = {val:.6g}" if isinstance(val, float) else f"{k} = {val}" for k, val in params.items())


def print_result(console: Console, result) -> None:
    d, v = result.design, result.verification
    console.print(f"[bold]{d.kind}[/bold] ({d.fmu}) for {d.plant.source}: {d.method}")
    if result.tuning is not None:
        console.print("method's parameters: " + _params(result.initial.params))
    console.print(("tuned parameters: " if result.tuning is not None else "parameters: ") + _params(d.params))
    for key in ("Kp", "Ki", "Kd"):
        if key in d.details:
            console.print(f"  {key} = {d.details[key]:.5g} (computed by the FMU from the poles)")
    if "poles" in d.details and d.kind != "pid2dof":
        console.print("  closed-loop poles of these gains on the first-order model: " +
                      ", ".join(f"{p[0]:.6g}{p[1]:+.6g}j" for p in d.details["poles"]))
    m = v.margins
    console.print(f"margins: gain_margin_db {m.gain_margin_db:.4g}, phase_margin_deg {m.phase_margin_deg:.4g}, "
                  f"delay_margin_s {m.delay_margin_s:.4g}, ms {m.ms:.4g}, max_ks {m.max_ks:.4g}, "
                  f"crossover_rad_s {m.crossover_rad_s:.4g}, stable {m.stable}")
    console.print(f"amplitudes [%]: {', '.join(f'{a:g}' for a in result.amplitudes)}")
    if result.tuning is not None:
        print_rows(console, "before tuning", result.initial_verification.rows)
        t = result.tuning
        console.print(f"tuning: {t['evaluations']} evaluations in {t['seconds']:.1f} s "
                      f"({t['evaluations_per_s']:.2f} evaluations/s, {t['steps_per_s'] / 1e6:.1f} M steps/s; start-up "
                      f"{t['start_up_s']:.1f} s apart); {t['message']}")
        console.print(f"ITAE sum before {result.initial_verification.itae:.4g} % s^2, after {v.itae:.4g} % s^2")
        if "robust" in t:
            print_validation(console, t["robust"])
    print_rows(console, "FMU co-simulation" + (" (after tuning)" if result.tuning else ""), v.rows)
    console.print(f"ITAE sum {v.itae:.4g} % s^2")
    if v.bench_rows is not None:
        print_rows(console, f"virtual bench {v.bench}", v.bench_rows)
    from tcpa_fmi.orchestration.controller_design.thesis import thesis_claims

    for claim in thesis_claims(d):
        mark = "[green]agrees[/green]" if claim.agrees else "[red]differs[/red]"
        console.print(f"thesis {mark}: {claim.thesis} -> {claim.measured}")
    for c in v.checks:
        mark = "[green]pass[/green]" if c.passed else "[red]FAIL[/red]"
        console.print(f"target {c.name} <= {c.target:g}: measured {c.measured:.4g} {mark}")


def print_validation(console: Console, robust) -> None:
    tr = robust["training"]
    console.print(f"robust: trained on {tr['drawn'] + tr['corners']} plants ({tr['drawn']} drawn, seed {tr['seed']}, "
                  f"+ {tr['corners']} corners); the scenario approach asks for N >= {robust['scenario_samples']} "
                  f"(eps = {1 - robust['pass_rate']:g}, beta = {1 - robust['confidence']:g}, "
                  f"d = {robust['design_variables']}; an indication: the tuning is not convex)")
    table = Table(title=f"robust validation: {robust['validation_samples']} fresh plants "
                        f"(seed {robust['validation_seed']}), {robust['steps_per_s'] / 1e6:.1f} M steps/s")
    for c in ("target", "bound", "passed", "pass rate", f"lower bound ({robust['confidence']:g})", "worst",
              "worst plant", ""):
        table.add_column(c, justify="right")
    for name, t in robust["targets"].items():
        ok = t["lower_bound"] >= robust["pass_rate"]
        table.add_row(name, f"{t['bound']:g}", f"{t['passed']}/{t['count']}", f"{100 * t['pass_rate']:.1f} %",
                      f"{t['lower_bound']:.4f}", f"{t['worst']:.4g}",
                      ", ".join(f"{k} = {v:.5g}" for k, v in t["worst_plant"].items()),
                      "[green]pass[/green]" if ok else "[red]FAIL[/red]")
    console.print(table)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.errors import ParameterError
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.controller_design import InfeasibleTargetError

    targets = targets_of(args)
    amplitudes = parse_amplitudes(args.amplitudes)
    if args.out is None and args.report is None:
        raise ScenarioError("-o", "-o", None, "give -o FILE.toml and/or --report DIR")
    console = Console()
    started = time.perf_counter()
    command = "tcpa-fmi design " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 2 else \
        f"tcpa-fmi design {args.plant} --controller {args.controller}"
    try:
        result = api.design(args.plant, args.controller, out=args.out, report=args.report, command=command,
                            targets=targets, amplitudes=amplitudes, fmu_dir=args.fmu_dir, tune=args.tune,
                            robust=tuple(args.robust), samples=args.samples, percentile=args.percentile,
                            scheduler=args.scheduler, workers=args.workers, seed=args.seed,
                            best_effort=args.best_effort, bench=not args.no_bench,
                            max_evaluations=args.max_evaluations, corners=not args.no_corners,
                            validate=args.validate, confidence=args.confidence, pass_rate=args.pass_rate)
    except ParameterError as exc:  # the plant or a target the method cannot use: name what was given
        given = f"design {args.plant} --controller {args.controller}"
        raise ParameterError([f"{given}: {problem}" for problem in exc.problems]) from exc
    except InfeasibleTargetError as exc:
        print_result(console, exc.result)  # what was reached; main prints the error and exits 1
        raise
    print_result(console, result)
    for path in result.files:
        console.print(f"wrote {path}")
    console.print(f"({time.perf_counter() - started:.1f} s)")
    return 0
