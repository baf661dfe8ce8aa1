"""Long fuzz of every FMU in both flavors, and the table of what each FMU accepts and refuses.

    python benchmarks/fuzz_fmus.py [--fmu-dir fmus/build] [--steps 1000000] [--flavor native|python|all]

For each FMU: ``--steps`` steps of random inputs across and beyond the physical range (no non-finite
output while the inputs are finite); every input set to NaN and +/-inf (must be refused naming it);
every parameter alone at NaN, +/-inf, 0, -1 and 1e12 (Integer: 0, -1, 1e9; String: "", "bogus"):
accepted and then 1000 finite steps, or refused naming the parameter.  Prints a markdown table per
flavor (the one in fmus/README.md) and exits 1 if any property is violated.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.fmus.fuzzing import PARAMETER_VALUES, FuzzedFmu, input_ranges  # noqa: E402


def _label(value) -> str:
    if isinstance(value, float):
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan" if math.isnan(value) else f"{value:g}")
    return repr(value)


def fuzz_one(path: Path, source: Path, steps: int) -> tuple[list[str], list[str]]:
    """Table rows and violated properties of one FMU."""
    fmu = FuzzedFmu(path)
    problems: list[str] = []
    rows: list[str] = []
    try:
        ranges, typical = input_ranges(source)
        start = time.perf_counter()
        outcome = fmu.fuzz_inputs(steps, seed=2026, ranges=ranges)
        elapsed = time.perf_counter() - start
        if outcome.problem:
            problems.append(f"{source.name} inputs: {outcome.problem}")
        for var in fmu.inputs:
            for value in (math.nan, math.inf, -math.inf):
                result = fmu.non_finite_input(var.name, value)
                if result.problem:
                    problems.append(f"{source.name}: {result.problem}")
        rows.append(f"| {source.name} | inputs | {outcome.steps} random steps in {elapsed:.1f} s"
                    f"{', stopped: ' + outcome.messages[-1] if outcome.messages else ''} | NaN, +/-inf |")
        for var in fmu.parameters:
            accepted, refused = [], []
            for value in PARAMETER_VALUES.get(var.type, ()):
                result = fmu.fuzz_parameter(var.name, value, 1000, typical)
                (accepted if result.accepted else refused).append(_label(value))
                if result.problem:
                    problems.append(f"{source.name}: {result.problem}")
            if accepted or refused:
                rows.append(f"| {source.name} | {var.name} | {', '.join(accepted) or '-'} | {', '.join(refused) or '-'} |")
    finally:
        fmu.close()
    return rows, problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build",
                        help="build folder: native FMUs in it, pythonfmu ones in its python/")
    parser.add_argument("--steps", type=int, default=1_000_000, help="random-input steps per FMU")
    parser.add_argument("--flavor", choices=["native", "python", "all"], default="all")
    args = parser.parse_args()
    folders = {"native": args.fmu_dir, "python": args.fmu_dir / "python"}
    flavors = list(folders) if args.flavor == "all" else [args.flavor]
    all_problems = []
    for flavor in flavors:
        print(f"\n### {flavor} flavor\n\n| FMU | variable | accepted | refused with a message naming it |\n|---|---|---|---|")
        for fmu in sorted(folders[flavor].glob("*.fmu")):
            rows, problems = fuzz_one(fmu, REPO / "fmus" / fmu.stem, args.steps)
            print("\n".join(rows), flush=True)
            all_problems += [f"[{flavor}] {p}" for p in problems]
    print(f"\n{len(all_problems)} violated properties")
    for problem in all_problems:
        print(" ", problem)
    return 1 if all_problems else 0


if __name__ == "__main__":
    sys.exit(main())
