"""Closed-loop steps per second of ``ch3_2_step`` (three FMUs at 1 ms) beside two baselines.

Measured in the same run on the same machine:

1. **FMU co-simulation**: orchestration.master.Master running the PI-AW case
   at a 6 % step (Reference -> PiController -> TcpaPlant FMUs, 20 000 steps);
2. **inline Python**: the same equations called directly from tcpa_fmi
   (reference_value, pi_output / pi_update, DiscreteStateSpace.step) in one loop;
3. **python-control**: the same discrete loop as a ``control.nlsys`` with
   dt = 1 ms, simulated by ``control.input_output_response``.

It also prints where the FMU time goes (per FMI call, measured on the raw
C functions) and checks that the three results agree.

Run:  python benchmarks/cosim_throughput.py [--repeat N]
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from pathlib import Path

import control
import numpy as np

from orchestration.master import Master
from orchestration.scenario import load_scenario
from tcpa_fmi import signals
from tcpa_fmi.controllers import pi
from tcpa_fmi.fmu.build import build_fmu
from tcpa_fmi.models import hammerstein
from tcpa_fmi.presets import load_preset

REPO = Path(__file__).resolve().parents[1]
H = 0.001


def parameters():
    plant = hammerstein.HammersteinParams(**{k: v for k, v in load_preset("ch3_2", "plant").items()
                                             if k in hammerstein.HammersteinParams.__dataclass_fields__})
    ctrl = pi.PiParams(**load_preset("ch3_2", "pi"))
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


def python_control_loop(n_steps: int) -> tuple[float, np.ndarray]:
    plant, ctrl, ref = parameters()
    system = hammerstein.discretize(plant, H)
    a, b, c = np.array(system.a), np.array(system.b), np.array(system.c)

    def update(t, x, u, params):
        r, xp, integral = u[0], x[:3], x[3]
        y = c @ xp
        out = pi.pi_output(ctrl, integral, r, y)
        return np.concatenate([a @ xp + b * out.v ** 2, [pi.pi_update(ctrl, integral, out, r, y, H)]])

    def output(t, x, u, params):
        return [c @ x[:3]]

    loop = control.nlsys(update, output, dt=H, states=4, inputs=1, outputs=1, name="pi_aw_loop")
    t = np.arange(n_steps + 1) * H
    r = np.array([signals.reference_value(ref, tk) for tk in t])
    start = time.perf_counter()
    response = control.input_output_response(loop, t, r, X0=np.zeros(4))
    return time.perf_counter() - start, np.asarray(response.outputs).ravel()


def fmu_loop(fmu_dir: Path) -> tuple[float, np.ndarray, int]:
    scenario = load_scenario("ch3_2_step")
    case = next(c for c in scenario.cases() if c.labels == {"controller": "PI-AW", "amplitude": 6})
    with Master(scenario, fmu_dir) as master:
        master.run_case(case)  # warm-up: imports inside the FMUs
        start = time.perf_counter()
        result = master.run_case(case)
        elapsed = time.perf_counter() - start
    return elapsed, result["plant.y"], len(result) - 1


def call_costs(fmu_dir: Path, n: int = 20000) -> dict[str, float]:
    """Microseconds per raw FMI call on the PiController FMU."""
    scenario = load_scenario("ch3_2_step")
    with Master(scenario, fmu_dir) as master:
        master.run_case(scenario.cases()[0])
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, help="built FMUs (default: build into a temporary folder)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions; the best is reported")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = args.fmu_dir
        if fmu_dir is None:
            fmu_dir = Path(tmp)
            for name in ("Reference", "PiController", "TcpaPlant"):
                build_fmu(REPO / "fmus" / name, fmu_dir)
        best_fmu = min((fmu_loop(fmu_dir) for _ in range(args.repeat)), key=lambda r: r[0])
        n = best_fmu[2]
        best_inline = min((inline_loop(n) for _ in range(args.repeat)), key=lambda r: r[0])
        best_control = python_control_loop(n)
        costs = call_costs(fmu_dir)
    print(f"ch3_2_step, PI-AW, 6 % step: {n} closed-loop steps of 1 ms")
    print(f"{'engine':<34}{'wall [s]':>10}{'steps/s':>12}")
    for label, (elapsed, *_ ) in (("FMU co-simulation (3 FMUs, FMPy)", best_fmu),
                                  ("inline Python (same equations)", best_inline),
                                  ("python-control nlsys", best_control)):
        print(f"{label:<34}{elapsed:>10.3f}{n / elapsed:>12.0f}")
    print("agreement with inline: FMU max |dy| = %.2e %%, python-control max |dy| = %.2e %%" % (
        np.max(np.abs(best_fmu[1] - best_inline[1])), np.max(np.abs(best_control[1] - best_inline[1]))))
    print("cost of one raw FMI call on a pythonfmu FMU [us]:")
    for label, us in costs.items():
        print(f"  {label:<28}{us:8.2f}")
    per_step = 3 * costs["fmi2DoStep"] + 2 * costs["fmi2SetReal (2 values)"] + 3 * costs["fmi2GetReal (3 values)"]
    print(f"  8 calls per closed-loop step ~ {per_step:.1f} us of {1e6 * best_fmu[0] / n:.1f} us measured")


if __name__ == "__main__":
    main()
