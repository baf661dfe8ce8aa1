"""Evaluations per second of ``tcpa-fmi design --tune`` (PI-AW on ``ch3_2``, SPEC 7).

One evaluation = the six step responses (1..6 %, 20 s at 1 ms) co-simulated with the native FMUs
and the native loop, plus Ms / max |K S| / stability of the sampled loop.  Reported:

- the tuner's own rate (``--tune``, nominal plant, Nelder-Mead budget as the CLI uses it);
- the split of one evaluation: FMU co-simulation vs. the loop figures (python-control);
- with ``--robust``: the robust mode's rate (N plants per evaluation) on a LocalCluster.

Run:  python benchmarks/design_tuner.py [--fmu-dir DIR] [--robust] [--samples N] [--workers K]
(DIR: native FMUs, default fmus/build)
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from tcpa_fmi.orchestration.controller_design.methods import Targets, design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.simulation import StepEvaluator
from tcpa_fmi.orchestration.controller_design.tuning import _Plants, tune_design

REPO = Path(__file__).resolve().parents[1]
AMPLITUDES = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build")
    parser.add_argument("--robust", action="store_true")
    parser.add_argument("--samples", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    base = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets(overshoot_pct=0.5))
    with StepEvaluator(base, AMPLITUDES, args.fmu_dir) as ev:
        ev.evaluate()
        n = 20
        start = time.perf_counter()
        for _ in range(n):
            ev.evaluate({"Kp": 60.0, "Ki": 20.0})
        simulate = (time.perf_counter() - start) / n
    plants = _Plants(base, [{}])
    n = 20
    start = time.perf_counter()
    for _ in range(n):
        plants.loop_figures({**base.params, "Kp": 60.0, "Ki": 20.0})
    loop = (time.perf_counter() - start) / n
    print(f"one evaluation: FMU co-simulation {1e3 * simulate:.1f} ms (6 x 20000 steps), "
          f"loop figures {1e3 * loop:.1f} ms")
    _, report = tune_design(base, AMPLITUDES, args.fmu_dir)
    print(f"--tune: {report['evaluations']} evaluations in {report['seconds']:.2f} s = "
          f"{report['evaluations_per_s']:.1f} evaluations/s; ITAE {report['objective_before']:.3f} -> "
          f"{report['objective_after']:.3f} % s^2")
    if args.robust:
        _, report = tune_design(base, AMPLITUDES, args.fmu_dir, robust=("plant.a0=pct:20", "plant.b0=pct:20"),
                                samples=args.samples, workers=args.workers, max_evaluations=20)
        print(f"--robust ({args.samples} plants, {args.workers} workers): {report['evaluations']} evaluations in "
              f"{report['seconds']:.2f} s = {report['evaluations_per_s']:.2f} evaluations/s "
              f"({report['evaluations_per_s'] * args.samples:.1f} plant evaluations/s)")


if __name__ == "__main__":
    main()
