"""Co-simulation steps per second of the heavier closed loops beside inline Python baselines.

Measured in the same run:

- ``ch3_3_dob``: Reference -> DobPiController -> TcpaPlant, 90 s at 1 ms (PI+DOB, 2 % step,
  coefficient switch at 45 s), against an inline loop of the same tcpa_fmi functions;
- ``ch3_3_dob_lab``: the same with the TcpaLabPlant FMU, and the share of the lab plant's
  own step (lab_update) in the co-simulation's time per step;
- ``ch4_3_arm``: Reference -> ArmPiAw -> 2 x ArmActuator -> ArmDynamics (five FMUs), 60 s,
  against an inline loop of the same functions.

Each co-simulation runs twice: the Python master loop on the pythonfmu FMUs
and the native loop on the native (C) FMUs.

Run:  python benchmarks/scenario_throughput.py [--fmu-dir DIR]
(DIR: a build folder, native FMUs in DIR and pythonfmu ones in DIR/python)
"""

from __future__ import annotations

import argparse
import random
import tempfile
import time
from pathlib import Path

import numpy as np

from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi import signals
from tcpa_fmi.controllers import arm_pi_aw, dob
from tcpa_fmi.fmu.build import build_fmu, build_native, flavor_dir, fmu_sources
from tcpa_fmi.models import arm, hammerstein, lab_plant
from tcpa_fmi.presets import load_preset

REPO = Path(__file__).resolve().parents[1]
H = 0.001


def fmu_run(fmu_dir: Path, scenario_id: str, labels: dict, loop: str) -> tuple[float, int]:
    scenario = load_scenario(scenario_id)
    case = next(c for c in scenario.cases() if c.labels == labels)
    with Master(scenario, fmu_dir, loop=loop) as master:
        master.run_case(case, stop_time=1.0)  # warm-up
        start = time.perf_counter()
        result = master.run_case(case)
        return time.perf_counter() - start, len(result) - 1


def _reference(preset: str, **changes) -> signals.ReferenceParams:
    return signals.ReferenceParams(**{**load_preset(preset, "reference"), **changes})


def inline_dob(n: int, lab: bool) -> tuple[float, float]:
    """Inline PI+DOB loop; returns (wall time, time spent in the plant step)."""
    params = dob.DobParams(**{k: v for k, v in load_preset("ch3_3", "dob").items()})
    filters = dob.discretize(params, H)
    state = dob.initial_state(filters)
    ref = _reference("ch3_3", kind="step", amplitude=2.0, start_time=5.0)
    if lab:
        plant = lab_plant.params_from_preset("lab_ch3_3")
        rng = lab_plant.make_rng(plant)
        x = lab_plant.initial_state(plant, rng)
        n_sub = lab_plant.substeps(plant, H)
    else:
        plant = hammerstein.HammersteinParams(**{k: v for k, v in load_preset("ch3_3_standing", "plant").items()
                                                 if k in hammerstein.HammersteinParams.__dataclass_fields__})
        system = hammerstein.discretize(plant, H)
        forced = hammerstein.discretize(hammerstein.HammersteinParams(order=1, a0=0.3248, b0=0.07245), H)
        x = system.zero_state()
    plant_time = 0.0
    clock = time.perf_counter
    start = clock()
    for k in range(n + 1):
        t = k * H
        r = signals.reference_value(ref, t)
        y = lab_plant.lab_output(plant, x).y if lab else system.output(x)
        out = dob.dob_output(params, filters, state, r, y)
        state = dob.dob_update(params, filters, state, out, r, y, H)
        p0 = clock()
        if lab:
            x = lab_plant.lab_update(plant, x, out.v, 0.0, 1.5 if t >= 45.0 else 0.0, H, rng, n_sub)
        else:
            if k == 45000:
                system = forced
            x = system.step(x, out.v * out.v)
        plant_time += clock() - p0
    return clock() - start, plant_time


def inline_arm(n: int) -> float:
    arm_params = arm.ArmParams(**load_preset("ch4_3_arm", "arm"))
    act = arm.ActuatorParams(**load_preset("ch4_3_arm", "actuator"))
    ctrl = arm_pi_aw.ArmPiAwParams(**load_preset("ch4_3_arm", "arm_pi_aw"))
    ref = _reference("ch4_3_arm")
    system = arm.actuator_system(act, H)
    x1 = x2 = system.zero_state()
    state = arm.initial_state(arm_params)
    integral = 0.0
    start = time.perf_counter()
    for k in range(n + 1):
        t = k * H
        r = signals.reference_value(ref, t)
        theta = state[0]
        out = arm_pi_aw.arm_pi_aw_output(ctrl, integral, r, theta)
        f1, f2 = system.output(x1), system.output(x2)
        integral = arm_pi_aw.arm_pi_aw_update(ctrl, integral, out, r, theta, H)
        x1 = system.step(x1, out.v1 * out.v1)
        x2 = system.step(x2, out.v2 * out.v2)
        state = arm.arm_step(arm_params, state, f1, f2, H)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, help="build folder (default: build into a temporary folder)")
    args = parser.parse_args()
    random.seed(0)
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = args.fmu_dir
        if fmu_dir is None:
            fmu_dir = Path(tmp)
            for source in fmu_sources(REPO / "fmus"):
                build_fmu(source, flavor_dir(fmu_dir, "python"))
                build_native(source, flavor_dir(fmu_dir, "native"))
        rows = []
        for scenario_id, labels, inline in (
            ("ch3_3_dob", {"controller": "PI+DOB", "amplitude": 2}, lambda n: inline_dob(n, False)),
            ("ch3_3_dob_lab", {"controller": "PI+DOB", "amplitude": 2}, lambda n: inline_dob(n, True)),
            ("ch4_3_arm", {"controller": "PI-AW"}, lambda n: (inline_arm(n), float("nan"))),
        ):
            wall, n = fmu_run(flavor_dir(fmu_dir, "python"), scenario_id, labels, "python")
            native_wall, _ = fmu_run(flavor_dir(fmu_dir, "native"), scenario_id, labels, "native")
            inline_wall, plant_time = inline(n)
            rows.append((scenario_id, n, wall, native_wall, inline_wall, plant_time))
    print(f"{'scenario':<16}{'steps':>8}{'pythonfmu [s]':>15}{'steps/s':>10}{'native [s]':>12}{'steps/s':>12}"
          f"{'inline [s]':>12}{'steps/s':>10}{'plant step share':>18}")
    for scenario_id, n, wall, native_wall, inline_wall, plant_time in rows:
        share = "" if np.isnan(plant_time) else f"{100 * plant_time / wall:.1f} %"
        print(f"{scenario_id:<16}{n:>8}{wall:>15.2f}{n / wall:>10.0f}{native_wall:>12.3f}{n / native_wall:>12.0f}"
              f"{inline_wall:>12.2f}{n / inline_wall:>10.0f}{share:>18}")
    print("pythonfmu: Python master loop on the pythonfmu FMUs; native: native loop on the native FMUs")
    print("plant step share: time of the plant's own step function (measured inline) over the pythonfmu "
          "loop's wall time")


if __name__ == "__main__":
    main()
