"""Instructions per communication step of the C master loop (callgrind), ch3_2_step PI-AW, noise-free.

Wall time on a shared machine varies by 2x from run to run; the instructions
the CPU executes do not.  This script runs a child Python under
``valgrind --tool=callgrind`` that makes one
:class:`tcpa_fmi.orchestration.master.Master` (``loop="native"``) on the native FMUs
and runs the PI-AW case of ``ch3_2_step`` (Reference -> PiController ->
TcpaPlant at 1 ms, as ``benchmarks/cosim_throughput.py`` does) for
``--steps`` and then ``2 --steps`` communication steps, collecting only
inside libffi's ``ffi_call`` (see :data:`COLLECTED`): the C loop's entry point
(``cosim_run``; ``tcpa_loop_run`` in older trees) with everything it calls (the
FMUs' fmi2GetReal/SetReal/DoStep, libm), and the few FMI calls Python makes
per run.  The difference of the two runs divided by ``--steps`` is what one
communication step costs, the per-run calls cancelled.

With ``--baseline DIR`` (a second checkout, its native FMUs in
``DIR/fmus/build``) the same child runs on that checkout too (``PYTHONPATH=DIR``,
so its Master, loop and FMUs are used) and the ratio is printed.

Needs valgrind and callgrind_annotate (about a minute per checkout).

With ``--plant foreign`` it compares TcpaPlant with ForeignPlant (``tests/fmus/foreign``, the same exact ZOH
written as a stranger would) in ch3_2_step: the C loop's *own* instructions per step, those executed in the
loop library's code (the self cost of its source files' lines), not in the FMUs' functions, libc or libm.
The loop library measured is compiled from the same C with the same flags for the baseline x86-64 CPU
(``-target x86_64-linux-gnu -mcpu=baseline``, :data:`BASELINE_CPU`, a cache file of its own): valgrind 3.19
does not decode every instruction of the host-CPU build.  The wall time per step of both (host build, FMUs
included, best of 7) is printed beside.  ``--steps`` at most 10000 (twice it must fit in ch3_2_step's 20 s).

Run:  python benchmarks/loop_instructions.py [--steps N] [--fmu-dir DIR] [--baseline DIR] [--keep DIR]
      python benchmarks/loop_instructions.py --plant foreign --steps 5000
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from checkouts import environment

REPO = Path(__file__).resolve().parents[1]
COLLECTED = "ffi_call"
"""The function of libffi through which ctypes calls C: the C loop's entry point (``cosim_run``, or
``tcpa_loop_run`` in older trees) and the per-run FMI calls from Python.  Callgrind is told to collect inside it
rather than inside the loop's entry point because valgrind 3.19 reads no symbols of the loop library that zig cc
links for the host (two writable segments), so it cannot find ``cosim_run`` by name."""

CHILD = """
import sys
from pathlib import Path
sys.path.insert(0, sys.argv[3])
from checkouts import orchestration

Master, load_scenario = orchestration("master").Master, orchestration("scenario").load_scenario

fmu_dir, steps = Path(sys.argv[1]), int(sys.argv[2])
scenario = load_scenario(sys.argv[4] if len(sys.argv) > 4 else "ch3_2_step")
case = next(c for c in scenario.cases() if c.labels == {"controller": "PI-AW", "amplitude": 6})
master = Master(scenario, fmu_dir, loop="native")
result = master.run_case(case, steps * 0.001)
master.close()
print(Path(orchestration().__file__).resolve().parent.parent, len(result))
"""


def child_command(checkout: Path, fmu_dir: Path, steps: int, scenario: Path | None = None) -> list[str]:
    """The child's command line: ``scenario`` (a file) in place of ch3_2_step."""
    python, _ = environment(checkout)
    return [python, "-c", CHILD, str(fmu_dir), str(steps), str(Path(__file__).resolve().parent),
            *([str(scenario)] if scenario is not None else [])]


def run_child(checkout: Path, command: list[str]) -> str:
    """Run ``command`` with the imports resolving to ``checkout``; its last line of output (checked)."""
    _, env = environment(checkout)
    env = {**env, **VALGRIND_SAFE}
    result = subprocess.run(command, env=env, cwd=checkout, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command[:3])} ... failed in {checkout}:\n{result.stderr[-3000:]}")
    line = result.stdout.strip().splitlines()[-1]
    imported = Path(line.split()[0])
    if imported.resolve() != checkout.resolve():
        raise RuntimeError(f"the run in {checkout} imported orchestration from {imported}")
    return line


VALGRIND_SAFE = {
    "NPY_DISABLE_CPU_FEATURES": "AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR",
    "OPENBLAS_CORETYPE": "Haswell",
}
"""The child's environment: NumPy's and OpenBLAS's runtime dispatch kept off AVX-512, whose EVEX and kmov
instructions valgrind 3.19 does not decode (it stops the child with SIGILL)."""


TOTALS = re.compile(r"^\s*([\d,]+)\s+\(100\.0%\)\s+PROGRAM TOTALS", re.MULTILINE)


def collected(checkout: Path, fmu_dir: Path, steps: int, keep: Path | None, label: str) -> int:
    """Instructions executed inside ``ffi_call`` (every call from Python into C through ctypes) in a run of
    ``steps`` steps on ``checkout`` under callgrind."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        valgrind = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--collect-atstart=no",
                    f"--toggle-collect={COLLECTED}"]
        line = run_child(checkout, [*valgrind, *child_command(checkout, fmu_dir, steps)])
        if int(line.split()[1]) != steps + 1:
            raise RuntimeError(f"{checkout}: {line.split()[1]} rows, expected {steps + 1}")
        annotated = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--auto=no", "--threshold=100", str(out)],
                                   capture_output=True, text=True, check=True).stdout
        if keep:
            keep.mkdir(parents=True, exist_ok=True)
            shutil.copy2(out, keep / f"callgrind.{label}.{steps}.out")
            (keep / f"callgrind.{label}.{steps}.txt").write_text(annotated, encoding="utf-8")
    match = TOTALS.search(annotated)
    if not match:
        raise RuntimeError(f"no instructions collected in {COLLECTED} on {checkout}:\n{annotated[:3000]}")
    return int(match.group(1).replace(",", ""))


def instructions_per_step(checkout: Path, fmu_dir: Path, steps: int, keep: Path | None,
                          label: str) -> tuple[int, int, float]:
    """The instructions inside ffi_call of a run of ``steps`` and of ``2 steps`` steps, and their difference
    per step: what one more step costs, the per-run calls (instantiation, initialisation, reset) cancelled."""
    run_child(checkout, child_command(checkout, fmu_dir, 10))  # outside valgrind: builds the loop library if need be
    one = collected(checkout, fmu_dir, steps, keep, label)
    two = collected(checkout, fmu_dir, 2 * steps, keep, label)
    return one, two, (two - one) / steps


WALL_CHILD = """
import sys, time
from pathlib import Path
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario

fmu_dir, steps = Path(sys.argv[1]), int(sys.argv[2])
scenario = load_scenario(sys.argv[3] if len(sys.argv) > 3 else "ch3_2_step")
case = next(c for c in scenario.cases() if c.labels == {"controller": "PI-AW", "amplitude": 6})
with Master(scenario, fmu_dir, loop="native") as master:
    walls = {}
    for n in (steps, 2 * steps):
        rows = len(master.run_case(case, n * 0.001))
        if rows != n + 1:
            sys.exit(f"{n} steps asked, {rows - 1} run: 2 --steps must fit in the scenario's stop time")
        best = float("inf")
        for _ in range(7):
            start = time.perf_counter()
            master.run_case(case, n * 0.001)
            best = min(best, time.perf_counter() - start)
        walls[n] = best
print((walls[2 * steps] - walls[steps]) / steps)
"""
"""Wall time of one more communication step [s] (best of 7 runs of N and of 2N steps, their difference / N):
the C loop with the FMUs' functions in it, for where valgrind cannot run the loop library."""


def foreign_scenario(folder: Path) -> Path:
    """A copy of ch3_2_step in ``folder`` whose plant is ForeignPlant (tests/fmus/foreign, built here) under its
    own names (voltage, position): the same arithmetic as TcpaPlant with preset ch3_2."""
    sys.path.insert(0, str(REPO))
    from tcpa_fmi.orchestration.scenario import load_scenario

    from tests.fmus.foreign.build import build_foreign_fmu

    build_foreign_fmu(folder / "plant", 2)
    text = load_scenario("ch3_2_step").path.read_text(encoding="utf-8")
    text = text.replace('fmu = "TcpaPlant"\npreset = "ch3_2"', 'fmu = "plant/ForeignPlant.fmu"')
    for own, foreign in {"plant.y": "plant.position", "plant.v": "plant.voltage"}.items():
        text = text.replace(f'"{own}"', f'"{foreign}"')
    path = folder / "ch3_2_foreign.toml"
    path.write_text(text, encoding="utf-8")
    return path


def wall_per_step(fmu_dir: Path, steps: int, scenario: Path | None) -> float:
    """:data:`WALL_CHILD`'s wall per step [s] in a fresh child of this tree."""
    command = [sys.executable, "-c", WALL_CHILD, str(fmu_dir), str(steps), *([str(scenario)] if scenario else [])]
    return float(run_plain(command).strip().splitlines()[-1])


def run_plain(command: list[str]) -> str:
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command[:2])} ... failed:\n{result.stderr[-3000:]}")
    return result.stdout


BASELINE_CPU = ("-target", "x86_64-linux-gnu", "-mcpu=baseline")
"""Extra zig cc flags of the loop library measured under callgrind (``--plant foreign``): the baseline x86-64
CPU, whose instructions valgrind 3.19 decodes."""

OWN_CHILD = """
import sys
from pathlib import Path
import tcpa_fmi.orchestration.native_loop.build as build
build.CFLAGS = build.CFLAGS + tuple(sys.argv[3].split())
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario

fmu_dir, steps = Path(sys.argv[1]), int(sys.argv[2])
scenario = load_scenario(sys.argv[4] if len(sys.argv) > 4 else "ch3_2_step")
case = next(c for c in scenario.cases() if c.labels == {"controller": "PI-AW", "amplitude": 6})
with Master(scenario, fmu_dir, loop="native") as master:
    rows = len(master.run_case(case, steps * 0.001))
print(build.build_library(), rows)
"""
"""A run of ``steps`` steps on the loop library built with the extra flags ``argv[3]``; prints its path."""

LINE = re.compile(r"^\s*([\d,]+)\s+\([\d.]+%\)\s+(\S+?):")


def loop_own_instructions(fmu_dir: Path, steps: int, scenario: Path | None, keep: Path | None, label: str) -> int:
    """Instructions executed in the loop library's own code (self cost of the lines of its C sources, under
    ``orchestration/core``) in a run of ``steps`` steps, the library built for :data:`BASELINE_CPU`."""
    core = (REPO / "orchestration" / "core").resolve()
    command = [sys.executable, "-c", OWN_CHILD, str(fmu_dir), str(steps), " ".join(BASELINE_CPU),
               *([str(scenario)] if scenario else [])]
    run_plain(command[:3] + [command[3], "10", *command[5:]])  # outside valgrind: builds the library if need be
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        valgrind = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--collect-atstart=no",
                    f"--toggle-collect={COLLECTED}"]
        result = subprocess.run([*valgrind, *command], cwd=REPO, capture_output=True, text=True,
                                env={**os.environ, **VALGRIND_SAFE})
        if result.returncode != 0:
            raise RuntimeError(f"callgrind run failed:\n{result.stderr[-3000:]}")
        rows = int(result.stdout.split()[-1])
        if rows != steps + 1:
            raise RuntimeError(f"{rows} rows, expected {steps + 1}")
        annotated = subprocess.run(["callgrind_annotate", "--auto=no", "--threshold=100", str(out)],
                                   capture_output=True, text=True, check=True).stdout
        if keep:
            keep.mkdir(parents=True, exist_ok=True)
            (keep / f"callgrind.{label}.{steps}.txt").write_text(annotated, encoding="utf-8")
    own = sum(int(m.group(1).replace(",", "")) for m in map(LINE.match, annotated.splitlines())
              if m and (REPO / m.group(2)).resolve().is_relative_to(core))  # callgrind_annotate: relative to cwd
    if own == 0:
        raise RuntimeError(f"no instructions attributed to {core} in the callgrind annotation")
    return own


def compare_plants(fmu_dir: Path, steps: int, keep: Path | None) -> None:
    """``--plant foreign``: ch3_2_step with TcpaPlant against the same with ForeignPlant, per step, C loop."""
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        sys.exit("valgrind and callgrind_annotate are needed (apt-get install valgrind)")
    with tempfile.TemporaryDirectory() as tmp:
        scenario = foreign_scenario(Path(tmp))
        own, counts = {}, {}
        for label, path in (("TcpaPlant", None), ("ForeignPlant", scenario)):
            one = loop_own_instructions(fmu_dir, steps, path, keep, label)
            two = loop_own_instructions(fmu_dir, 2 * steps, path, keep, label)
            counts[label], own[label] = (one, two), (two - one) / steps
        wall = {"TcpaPlant": wall_per_step(fmu_dir, steps, None), "ForeignPlant": wall_per_step(fmu_dir, steps, scenario)}
    print(f"ch3_2_step, PI-AW, 6 % step, C loop + native FMUs, TcpaPlant vs ForeignPlant (FMI 2.0 CS, same exact "
          f"ZOH): the loop library's own instructions (callgrind self cost of orchestration/core's lines; the "
          f"library built for the baseline x86-64 CPU) in runs of {steps} and {2 * steps} steps, difference / "
          f"{steps}; beside it the wall per step, FMUs included (host build, best of 7)")
    for label in own:
        one, two = counts[label]
        print(f"  {label:<12} {one:>12,} {two:>12,} loop instructions  {own[label]:8.1f} per step   "
              f"wall {wall[label] * 1e9:8.1f} ns per step")
    print(f"  ratio foreign / own: {own['ForeignPlant'] / own['TcpaPlant']:.3f}x loop instructions per step "
          f"(target <= 1.2x), {wall['ForeignPlant'] / wall['TcpaPlant']:.2f}x wall")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=100_000, help="communication steps of the run")
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build",
                        help="this tree's native FMUs (default: fmus/build)")
    parser.add_argument("--baseline", type=Path, help="another checkout measured the same way (its fmus/build)")
    parser.add_argument("--baseline-fmu-dir", type=Path, help="its native FMUs (default: BASELINE/fmus/build)")
    parser.add_argument("--keep", type=Path, help="folder to keep the callgrind profiles and annotations in")
    parser.add_argument("--plant", choices=("own", "foreign"), default="own",
                        help="foreign: TcpaPlant against ForeignPlant (tests/fmus/foreign): the loop's own "
                             "instructions per step")
    args = parser.parse_args()
    if args.plant == "foreign":
        compare_plants(args.fmu_dir, args.steps, args.keep)
        return
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        sys.exit("valgrind and callgrind_annotate are needed (apt-get install valgrind)")
    trees = [("this tree", REPO, args.fmu_dir)]
    if args.baseline:
        trees.insert(0, ("baseline", args.baseline, args.baseline_fmu_dir or args.baseline / "fmus" / "build"))
    per_step = {}
    print(f"ch3_2_step, PI-AW, 6 % step, C loop + native FMUs: callgrind instructions inside {COLLECTED} "
          f"(the C loop and every FMI call from Python) of runs of {args.steps} and {2 * args.steps} steps "
          f"of 1 ms; per step: their difference / {args.steps}")
    for label, checkout, fmu_dir in trees:
        one, two, per_step[label] = instructions_per_step(checkout, fmu_dir, args.steps, args.keep,
                                                          label.replace(" ", "_"))
        print(f"  {label:<10} {checkout!s:<24} {one:>14,} {two:>14,} instructions  "
              f"{per_step[label]:>9,.1f} per step")
    if args.baseline:
        print(f"  ratio {per_step['baseline'] / per_step['this tree']:.2f}x fewer instructions per step")


if __name__ == "__main__":
    main()
