"""Speed of ``tcpa-fmi design --tune`` (PI-AW on ``ch3_2``, SPEC 7) beside two concurrent C loops, in one run.

Measured one after the other, on the native FMUs of ``--fmu-dir``:

1. **two C loops** (the reference), before and after the tuning runs: two spawned processes, started
   together, each running every case of the design's step scenario (six steps of 1..6 %, 20 s at 1 ms)
   on the native loop (``Master``, FMUs loaded once) after a warm-up run; their steps/s summed.
2. **the client's per-plant work**: the robust mode's plant set (ZOH of every plant, its frequency response)
   and the loop figures of one candidate (Ms, max |K S|, stability) per plant, for ``--validate`` plants.
3. **--tune** (nominal plant, in this process, the CLI's budget): evaluations/s, steps/s and the
   efficiency against one C loop (half the two loops).
4. **--robust** (``--samples`` plants + the 4 corners of a0, b0 = pct:20, ``--max-evaluations``, on a
   LocalCluster of ``--workers``), then its validation draw of ``--validate`` plants: steps/s of each
   against the two C loops; the start-up (cluster, FMUs shipped and loaded) apart.

A step is one ``fmi2DoStep`` of the three FMUs.

Run:  python benchmarks/design_tuner.py [--fmu-dir DIR] [--samples N] [--validate M] [--workers K]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from pathlib import Path

from tcpa_fmi.orchestration.controller_design.methods import Targets, design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.simulation import step_scenario
from tcpa_fmi.orchestration.controller_design.tuning import PlantSet, draw_plants, tune_design

REPO = Path(__file__).resolve().parents[1]
AMPLITUDES = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
ROBUST = ("plant.a0=pct:20", "plant.b0=pct:20")
LOOPS = 2


def base_design():
    return design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets(overshoot_pct=0.5))


def c_loop(fmu_dir: str, barrier, results) -> None:
    """One reference process: every case of the design's step scenario on the native loop; put its steps/s."""
    from tcpa_fmi.orchestration.master import Master

    scenario = step_scenario(base_design(), AMPLITUDES)
    steps = int(round((scenario.stop_time - scenario.start_time) / scenario.step_size))
    with Master(scenario, Path(fmu_dir)) as master:
        cases = scenario.cases()
        master.run_arrays(cases[0])  # warm-up: library loaded, caches filled
        barrier.wait()
        began = time.perf_counter()
        for _ in range(3):
            for case in cases:
                master.run_arrays(case)
        results.put(3 * len(cases) * steps / (time.perf_counter() - began))


def two_c_loops(fmu_dir: Path) -> float:
    """Steps/s of :func:`c_loop` in ``LOOPS`` concurrent processes, summed."""
    context = multiprocessing.get_context("spawn")
    barrier, results = context.Barrier(LOOPS), context.Queue()
    processes = [context.Process(target=c_loop, args=(str(fmu_dir), barrier, results)) for _ in range(LOOPS)]
    for p in processes:
        p.start()
    rates = [results.get(timeout=600) for _ in processes]
    for p in processes:
        p.join()
    return sum(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus" / "build")
    parser.add_argument("--samples", type=int, default=16, help="robust: plants drawn (default: %(default)s)")
    parser.add_argument("--validate", type=int, default=1000, help="robust: validation plants (default: %(default)s)")
    parser.add_argument("--max-evaluations", type=int, default=20, help="robust: budget (default: %(default)s)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores, load average {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    base = base_design()
    loops = [two_c_loops(args.fmu_dir)]
    print(f"two C loops: {loops[0] / 1e6:.2f} M steps/s (summed)")

    plants = draw_plants(base, ROBUST, args.validate, seed=2)
    began = time.perf_counter()
    plant_set = PlantSet(base, plants)
    set_up = time.perf_counter() - began
    began = time.perf_counter()
    plant_set.loop_figures({**base.params, "Kp": 60.0, "Ki": 20.0})
    figures = time.perf_counter() - began
    print(f"client per plant ({args.validate} plants): plant set {1e3 * set_up / len(plants):.4f} ms, "
          f"loop figures of a candidate {1e3 * figures / len(plants):.4f} ms")

    _, nominal = tune_design(base, AMPLITUDES, args.fmu_dir)
    _, robust = tune_design(base, AMPLITUDES, args.fmu_dir, robust=ROBUST, samples=args.samples,
                            workers=args.workers, max_evaluations=args.max_evaluations, validate=args.validate)
    loops.append(two_c_loops(args.fmu_dir))
    reference = sum(loops) / len(loops)
    print(f"two C loops after: {loops[1] / 1e6:.2f} M steps/s; reference (mean) {reference / 1e6:.2f} M steps/s")
    print(f"--tune (1 plant, in this process): {nominal['evaluations']} evaluations in {nominal['seconds']:.2f} s = "
          f"{nominal['evaluations_per_s']:.1f} evaluations/s, {nominal['steps_per_s'] / 1e6:.2f} M steps/s = "
          f"{nominal['steps_per_s'] / (reference / LOOPS):.0%} of one C loop; ITAE "
          f"{nominal['objective_before']:.3f} -> {nominal['objective_after']:.3f} % s^2")
    v = robust["robust"]
    print(f"--robust ({robust['plants']} plants: {args.samples} drawn + {v['training']['corners']} corners; "
          f"{args.workers} workers): start-up {robust['start_up_s']:.2f} s apart; {robust['evaluations']} evaluations "
          f"in {robust['seconds']:.2f} s = {robust['evaluations_per_s']:.2f} evaluations/s, "
          f"{robust['steps_per_s'] / 1e6:.2f} M steps/s = {robust['steps_per_s'] / reference:.0%} of two C loops")
    print(f"validation ({v['validation_samples']} plants): {v['seconds']:.2f} s, {v['steps_per_s'] / 1e6:.2f} M steps/s "
          f"= {v['steps_per_s'] / reference:.0%} of two C loops; lower bounds "
          + ", ".join(f"{k} {t['lower_bound']:.4f}" for k, t in v["targets"].items())
          + f"; the scenario approach asks for N >= {v['scenario_samples']}")


if __name__ == "__main__":
    main()
