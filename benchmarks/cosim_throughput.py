"""Closed-loop steps per second of ``ch3_2_step`` PI-AW (three FMUs at 1 ms), five ways, in one run.

Reference -> PiController -> TcpaPlant, the PI-AW case at a 6 % step, one
core, measured in the same process one after the other:

1. **inline pure Python**: the same equations called directly from tcpa_fmi
   (reference_value, pi_output / pi_update, DiscreteStateSpace.step) in one loop;
2. **Python loop + pythonfmu FMUs**: tcpa_fmi.orchestration.master.Master with
   ``loop="python"`` on the pythonfmu flavor;
3. **Python loop + native FMUs**: the same loop on the native (C) flavor;
4. **native loop + native FMUs**: ``loop="native"`` (tcpa_fmi.orchestration.native_loop);
5. **libcosim + native FMUs**: tcpa_fmi.orchestration.libcosim_check.run_with_libcosim
   (libcosim's fixed-step Jacobi algorithm, one step of lag per feedthrough
   connection, so its y is not expected to equal the others bit for bit);
   at most 9 999 steps (its observer buffers 10 000 samples), the time of a 1-step run
   (loading the FMUs) subtracted.

Each engine runs ``--steps`` communication steps (the pythonfmu row a tenth of
them), best of ``--repeat``, after a warm-up run, on a Master created once
(FMUs loaded once, ``fmi2Reset`` between runs) as in ``tcpa-fmi run``.  The script then checks the
results: native loop = Python loop bit for bit, each flavor against the
inline loop, and prints the cost of one raw FMI call on each flavor.

With ``--baseline DIR`` (a second checkout, e.g. of an earlier commit, its FMUs
built in ``DIR/fmus/build``) the native loop + native FMUs row is measured on
that checkout too, in the same run: the same runner in a subprocess whose
imports resolve to ``DIR`` (its loop, its Master, its FMUs), run before and
after this tree's and the best of each taken.  The script prints both, their
ratio, the nanoseconds per step and per FMI call (a step's
fmi2GetReal/SetReal/DoStep calls, counted from the plan), and whether the two
give the same plant.y bit for bit.

Run:  python benchmarks/cosim_throughput.py [--fmu-dir DIR] [--steps N] [--repeat N] [--baseline DIR]
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import json
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

from checkouts import environment, orchestration

Master = orchestration("master").Master  # either layout: the --baseline child imports another checkout's
Case, Scenario, load_scenario = (getattr(orchestration("scenario"), n) for n in ("Case", "Scenario", "load_scenario"))
from tcpa_fmi import signals
from tcpa_fmi.controllers import pi
from tcpa_fmi.models import hammerstein
from tcpa_fmi.presets import load_preset

REPO = Path(__file__).resolve().parents[1]
H = 0.001
FMUS = ("Reference", "PiController", "TcpaPlant")


def parameters():
    plant = hammerstein.HammersteinParams(**{k: v for k, v in load_preset("ch3_2", "plant").items()
                                             if k in hammerstein.HammersteinParams.__dataclass_fields__})
    ctrl = pi.PiParams(**{**load_preset("ch3_2", "pi"), "anti_windup": True})
    ref = signals.ReferenceParams(**{**load_preset("ch3_2", "reference"), "amplitude": 6.0, "start_time": 1.0})
    return plant, ctrl, ref


def inline_loop(n_steps: int) -> tuple[float, np.ndarray]:
    plant, ctrl, ref = parameters()
    system = hammerstein.discretize(plant, H)
    x = system.zero_state()
    integral = 0.0
    ys = []
    start = time.perf_counter()
    for k in range(n_steps + 1):
        t = k * H
        r = signals.reference_value(ref, t)
        y = system.output(x)
        out = pi.pi_output(ctrl, integral, r, y)
        ys.append(y)
        integral = pi.pi_update(ctrl, integral, out, r, y, H)
        x = system.step(x, hammerstein.joule_input(out.v))
    return time.perf_counter() - start, np.array(ys)


def pi_aw_case(scenario: Scenario) -> Case:
    return next(c for c in scenario.cases() if c.labels == {"controller": "PI-AW", "amplitude": 6})


def master_loop(fmu_dir: Path, loop: str) -> Callable[[int], tuple[float, np.ndarray]]:
    """A runner of ``n`` steps on one Master (FMUs loaded once, reset between runs)."""
    scenario = load_scenario("ch3_2_step")
    case = pi_aw_case(scenario)
    master = Master(scenario, fmu_dir, loop=loop)

    def run(n_steps: int) -> tuple[float, np.ndarray]:
        start = time.perf_counter()
        result = master.run_case(case, n_steps * H)
        return time.perf_counter() - start, result["plant.y"]

    run.close = master.close
    return run


LIBCOSIM_STEPS = 9_999
"""Steps whose 10 000 samples libcosimpy's time-series observer buffers by default (run_with_libcosim fails beyond)."""


def libcosim_loop(fmu_dir: Path) -> Callable[[int], tuple[float, np.ndarray]]:
    """A runner of ``n`` steps with libcosim; the set-up (loading the FMUs, a 1-step run) is subtracted."""
    from tcpa_fmi.orchestration.libcosim_check import run_with_libcosim

    scenario = load_scenario("ch3_2_step")
    case = pi_aw_case(scenario)

    def timed(n_steps: int) -> tuple[float, np.ndarray]:
        start = time.perf_counter()
        result = run_with_libcosim(scenario, case, fmu_dir, n_steps * H)
        return time.perf_counter() - start, result["plant.y"]

    def run(n_steps: int) -> tuple[float, np.ndarray]:
        setup = min(timed(1)[0] for _ in range(3))
        elapsed, y = timed(n_steps)
        return elapsed - setup, y

    run.close = lambda: None
    return run


def best_of(run: Callable[[int], tuple[float, np.ndarray]], n_steps: int, repeat: int) -> tuple[float, np.ndarray]:
    run(min(n_steps, 1000))  # warm-up: imports inside pythonfmu FMUs, first-use builds, caches
    return min((run(n_steps) for _ in range(repeat)), key=lambda r: r[0])


def call_costs(fmu_dir: Path, n: int = 20000) -> dict[str, float]:
    """Microseconds per raw FMI call on the PiController FMU of ``fmu_dir``."""
    scenario = load_scenario("ch3_2_step")
    with Master(scenario, fmu_dir) as master:
        master.run_case(scenario.cases()[0], 0.01)
        inst = master._instances["controller"]
        dll, comp = inst.fmu.dll, inst.fmu.component
        vr_in = (ctypes.c_uint * 2)(inst.variables["r"].valueReference, inst.variables["y"].valueReference)
        val_in = (ctypes.c_double * 2)(1.0, 0.5)
        vr_out = (ctypes.c_uint * 3)(*(inst.variables[v].valueReference for v in ("v", "u", "u_c")))
        val_out = (ctypes.c_double * 3)()
        costs = {}
        for label, fn in (("fmi2SetReal (2 values)", lambda: dll.fmi2SetReal(comp, vr_in, 2, val_in)),
                          ("fmi2GetReal (3 values)", lambda: dll.fmi2GetReal(comp, vr_out, 3, val_out)),
                          ("fmi2DoStep", lambda: dll.fmi2DoStep(comp, 0.0, H, 1))):
            start = time.perf_counter()
            for _ in range(n):
                fn()
            costs[label] = (time.perf_counter() - start) / n * 1e6
    return costs


def calls_per_step(fmu_dir: Path) -> int:
    """FMI calls of one communication step of the PI-AW case: GetReal of the state-only outputs, SetReal of
    the inputs, GetReal of the feedthrough outputs (each per component that has any) and every DoStep."""
    scenario = load_scenario("ch3_2_step")
    with Master(scenario, fmu_dir) as master:
        plan = master.plan(pi_aw_case(scenario))
    return sum(bool(c.state) + bool(c.inputs) + bool(c.feedthrough) + 1 for c in plan.components)


def native_loop_worker(fmu_dir: Path, steps: int, repeat: int) -> None:
    """The native loop + native FMUs row alone, as JSON on stdout (the --baseline subprocess runs this)."""
    run = master_loop(fmu_dir, "native")
    try:
        elapsed, y = best_of(run, steps, repeat)
    finally:
        run.close()
    print(json.dumps({"steps": steps, "elapsed": elapsed, "y": hashlib.sha256(np.ascontiguousarray(y)).hexdigest(),
                      "orchestration": str(Path(orchestration().__file__).resolve().parent.parent)}))


def baseline_row(checkout: Path, fmu_dir: Path, steps: int, repeat: int) -> dict:
    """:func:`native_loop_worker` run on another checkout: its Master, loop and FMUs (imports resolve there)."""
    python, env = environment(checkout)
    command = [python, str(Path(__file__).resolve()), "--worker", "--fmu-dir", str(fmu_dir),
               "--steps", str(steps), "--repeat", str(repeat)]
    out = subprocess.run(command, env=env, cwd=checkout, capture_output=True, text=True, check=True).stdout
    row = json.loads(out.strip().splitlines()[-1])
    if Path(row["orchestration"]).resolve() != checkout.resolve():
        raise RuntimeError(f"the baseline run imported {row['orchestration']}, not {checkout}")
    return row


def build(fmu_dir: Path) -> None:
    from tcpa_fmi.fmu.build import build_fmu, build_native, flavor_dir

    for name in FMUS:
        build_native(REPO / "fmus" / name, flavor_dir(fmu_dir, "native"))
        build_fmu(REPO / "fmus" / name, flavor_dir(fmu_dir, "python"))


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}, " \
           f"Python {platform.python_version()}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path,
                        help="build folder holding the native FMUs and python/ the pythonfmu ones "
                             "(default: build the three FMUs into a temporary folder)")
    parser.add_argument("--steps", type=int, default=200_000, help="steps per run (pythonfmu row: a tenth)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions; the best is reported")
    parser.add_argument("--no-libcosim", action="store_true", help="skip the libcosim row")
    parser.add_argument("--baseline", type=Path,
                        help="another checkout whose native loop + native FMUs row is measured too (same run)")
    parser.add_argument("--baseline-fmu-dir", type=Path, help="its native FMUs (default: BASELINE/fmus/build)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        native_loop_worker(args.fmu_dir, args.steps, args.repeat)
        return
    from tcpa_fmi.fmu.build import flavor_dir

    n = args.steps
    rows: dict[str, tuple[int, float, np.ndarray]] = {}
    baseline: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = args.fmu_dir
        if fmu_dir is None:
            fmu_dir = Path(tmp)
            build(fmu_dir)
        native, python = flavor_dir(fmu_dir, "native"), flavor_dir(fmu_dir, "python")
        if args.baseline:  # before this tree's rows and again after them: the machine's load drifts
            baseline_fmus = args.baseline_fmu_dir or args.baseline / "fmus" / "build"
            baseline.append(baseline_row(args.baseline, baseline_fmus, n, args.repeat))
        engines = [
            ("inline pure Python", n, lambda: inline_loop),
            ("Python loop + pythonfmu FMUs", n // 10, lambda: master_loop(python, "python")),
            ("Python loop + native FMUs", n, lambda: master_loop(native, "python")),
            ("native loop + native FMUs", n, lambda: master_loop(native, "native")),
        ]
        if not args.no_libcosim:
            engines.append(("libcosim + native FMUs", min(n, LIBCOSIM_STEPS), lambda: libcosim_loop(native)))
        for label, steps, make in engines:
            run = make()
            try:
                elapsed, y = best_of(run, steps, args.repeat)
            finally:
                getattr(run, "close", lambda: None)()
            rows[label] = (steps, elapsed, y)
        if args.baseline:
            baseline.append(baseline_row(args.baseline, baseline_fmus, n, args.repeat))
        costs = {flavor: call_costs(folder) for flavor, folder in (("pythonfmu", python), ("native", native))}
        calls = calls_per_step(native)

    print(f"ch3_2_step, PI-AW, 6 % step: closed-loop steps of 1 ms, one process, best of {args.repeat}")
    print(f"machine: {machine()}")
    print(f"{'engine':<32}{'steps':>9}{'wall [s]':>10}{'steps/s':>13}{'vs inline':>11}")
    inline_rate = rows["inline pure Python"][0] / rows["inline pure Python"][1]
    for label, (steps, elapsed, _) in rows.items():
        rate = steps / elapsed
        print(f"{label:<32}{steps:>9}{elapsed:>10.3f}{rate:>13,.0f}{rate / inline_rate:>10.2f}x")

    y_inline = rows["inline pure Python"][2]
    print("agreement of plant.y:")
    same = np.array_equal(rows["native loop + native FMUs"][2], rows["Python loop + native FMUs"][2])
    print(f"  native loop vs Python loop (native FMUs): {'bit-identical' if same else 'DIFFERENT'}")
    for label in ("Python loop + pythonfmu FMUs", "native loop + native FMUs", "libcosim + native FMUs"):
        if label in rows:
            y = rows[label][2]
            print(f"  {label:<30} max |y - y_inline| = {np.max(np.abs(y - y_inline[:len(y)])):.3e} %")
    print("cost of one raw FMI call on PiController from Python (ctypes) [us]:")
    print(f"  {'call':<26}" + "".join(f"{flavor:>12}" for flavor in costs))
    for call in costs["native"]:
        print(f"  {call:<26}" + "".join(f"{costs[flavor][call]:>12.3f}" for flavor in costs))
    if baseline:
        print_baseline(args.baseline, baseline, rows["native loop + native FMUs"], calls)


def print_baseline(checkout: Path, baseline: list[dict], new: tuple[int, float, np.ndarray], calls: int) -> None:
    """The native loop + native FMUs row of ``checkout`` beside this tree's, measured in the same run."""
    steps, elapsed, y = new
    before = min(baseline, key=lambda row: row["elapsed"])
    ns_before, ns_new = before["elapsed"] / before["steps"] * 1e9, elapsed / steps * 1e9
    walls = ", ".join(f"{row['elapsed']:.3f}" for row in baseline)
    print(f"native loop + native FMUs, {checkout} (baseline) beside this tree, same run "
          f"(baseline: the best of its runs before and after this tree's, {walls} s):")
    print(f"  {'':<12}{'steps':>9}{'wall [s]':>10}{'steps/s':>13}{'ns/step':>10}{'ns/FMI call':>13}")
    for label, n, wall in (("baseline", before["steps"], before["elapsed"]), ("this tree", steps, elapsed)):
        ns = wall / n * 1e9
        print(f"  {label:<12}{n:>9}{wall:>10.3f}{n / wall:>13,.0f}{ns:>10.1f}{ns / calls:>13.1f}")
    same = before["y"] == hashlib.sha256(np.ascontiguousarray(y)).hexdigest()
    print(f"  ratio {ns_before / ns_new:.2f}x ({calls} FMI calls per step); plant.y "
          f"{'bit-identical' if same else 'DIFFERENT'} to the baseline's")


if __name__ == "__main__":
    main()
