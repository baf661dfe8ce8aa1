"""Model exchange: RK4 and CVODE in the C loop against FMPy's CVODE on the same FMU, horizon and closed form.

ForeignPlant (``tests/fmus/foreign``, an FMU not made by tcpa-fmi) runs alone in model exchange with its
``voltage`` held at ``--voltage`` from t = 0 over ``--stop-time`` seconds, sampled every ``--step-size``
seconds, three times:

- tcpa-fmi: a one-component scenario (``interface = "me"``, ``solver = { method = "rk4", step = ... }``)
  through :class:`tcpa_fmi.orchestration.master.Master` with ``loop="native"`` (the C loop integrates);
- tcpa-fmi: the same with ``solver = { method = "cvode", rtol = ... }`` (the C loop calls FMPy's SUNDIALS 7
  CVODE, ``orchestration/core/me_cvode.c``);
- FMPy: ``fmpy.simulate_fmu(..., fmi_type="ModelExchange", solver="CVode", relative_tolerance=...)`` with the
  same output interval.

Both are compared with the closed form (``tests/fmus/foreign/closed_form.py``, partial fractions of G): the
maximum error of ``position`` [%] over every sample.  Wall times are the best of ``--repeats`` calls after one
warm-up call each, measured in this run.  The headline is one run: ``Master.run_case`` on a Master made once
(reset, initialisation, the run, the recorded array) against ``simulate_fmu`` on the FMU unpacked once
(loading, instantiation, initialisation, the run, freeing; FMPy keeps no instance between calls).  The
whole calls from the ``.fmu`` file (unpacking and, for tcpa-fmi, the Master's setup included) follow.
The target (issue 26 item 7): at an RK4 error no larger than CVODE's, RK4's wall is at most 1/20 of CVODE's.

Run:  python benchmarks/model_exchange.py [--stop-time T] [--rk4-step H] [--rtol R] [--repeats N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import tomllib
import zipfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.fmus.foreign.build import build_foreign_fmu
from tests.fmus.foreign.closed_form import held_response

TARGET = 20.0
"""CVODE's wall over RK4's that the issue asks for at least."""


def scenario_text(fmu: Path, stop_time: float, step_size: float, solver: str, voltage: float) -> str:
    """A scenario of ForeignPlant alone in model exchange, integrated by ``solver`` (a TOML inline table)."""
    return f"""
id = "foreign_me_benchmark"
stop_time = {stop_time!r}
step_size = {step_size!r}
record = ["plant.position"]
[[events]]
time = 0.0
set = {{ "plant.voltage" = {voltage!r} }}
[components.plant]
fmu = "{fmu}"
interface = "me"
solver = {solver}
"""


def best_wall(call, repeats: int):
    """The result of ``call()`` and the best wall time [s] of ``repeats`` calls after one warm-up call."""
    result = call()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        best = min(best, time.perf_counter() - start)
    return result, best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stop-time", type=float, default=5.0, help="horizon [s]")
    parser.add_argument("--step-size", type=float, default=0.001, help="communication / output interval [s]")
    parser.add_argument("--rk4-step", type=float, default=0.001, help="RK4's fixed step [s]")
    parser.add_argument("--rtol", type=float, default=1e-8, help="CVODE's relative tolerance")
    parser.add_argument("--voltage", type=float, default=10.0, help="voltage held from t = 0 [V]")
    parser.add_argument("--repeats", type=int, default=5, help="timed calls of each (the best counts)")
    args = parser.parse_args()

    import fmpy
    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.scenario import parse_scenario

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        fmu = build_foreign_fmu(folder / "fmu", 2, stop_time=args.stop_time, step_size=args.step_size)
        scenarios = {}
        for method, solver in (("rk4", f'{{ method = "rk4", step = {args.rk4_step!r} }}'),
                               ("cvode", f'{{ method = "cvode", rtol = {args.rtol!r} }}')):
            path = folder / f"foreign_me_benchmark_{method}.toml"
            text = scenario_text(fmu, args.stop_time, args.step_size, solver, args.voltage)
            path.write_text(text, encoding="utf-8")
            scenarios[method] = parse_scenario(path, tomllib.loads(text))
        scenario = scenarios["rk4"]
        case = scenario.cases()[0]

        unzipped = folder / "unzipped"
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(unzipped)
        description = fmpy.read_model_description(str(unzipped))

        def theirs(filename: Path):
            return fmpy.simulate_fmu(str(filename), model_description=description, fmi_type="ModelExchange",
                                     solver="CVode", relative_tolerance=args.rtol, stop_time=args.stop_time,
                                     output_interval=args.step_size, start_values={"voltage": args.voltage},
                                     output=["position"])

        def ours_whole():
            with Master(scenario, REPO / "fmus" / "build", loop="native") as master:
                return master.run_case(case)

        with Master(scenario, REPO / "fmus" / "build", loop="native") as master:
            rk4, rk4_wall = best_wall(lambda: master.run_case(case), args.repeats)
        with Master(scenarios["cvode"], REPO / "fmus" / "build", loop="native") as master:
            if master.loop != "native":
                raise SystemExit("FMPy's SUNDIALS 7 does not load for the C loop: no CVODE-in-the-C-loop line")
            c_cvode, c_cvode_wall = best_wall(lambda: master.run_case(scenarios["cvode"].cases()[0]), args.repeats)
        cvode, cvode_wall = best_wall(lambda: theirs(unzipped), args.repeats)
        _, rk4_whole = best_wall(ours_whole, args.repeats)
        _, cvode_whole = best_wall(lambda: theirs(fmu), args.repeats)

    rk4_error = float(np.max(np.abs(rk4["plant.position"] - held_response(rk4["time"], [0.0], [args.voltage]))))
    cvode_error = float(np.max(np.abs(cvode["position"] - held_response(cvode["time"], [0.0], [args.voltage]))))
    c_cvode_error = float(np.max(np.abs(c_cvode["plant.position"]
                                        - held_response(c_cvode["time"], [0.0], [args.voltage]))))
    ratio = cvode_wall / rk4_wall
    span = float(np.ptp(held_response(rk4["time"], [0.0], [args.voltage])))
    print(f"ForeignPlant (FMI 2.0) in model exchange, voltage {args.voltage:g} V from t = 0, {args.stop_time:g} s "
          f"sampled every {args.step_size:g} s ({len(rk4['time'])} and {len(cvode['time'])} samples); "
          f"error = max |position - closed form| over the samples (range {span:.4g} %); wall = best of "
          f"{args.repeats} calls; one run each")
    print(f"  tcpa-fmi C loop, RK4 step {args.rk4_step:g} s:     wall {rk4_wall * 1e3:9.2f} ms   "
          f"max error {rk4_error:.3e} %")
    print(f"  tcpa-fmi C loop, CVODE rtol {args.rtol:g}:   wall {c_cvode_wall * 1e3:9.2f} ms   "
          f"max error {c_cvode_error:.3e} %")
    print(f"  fmpy.simulate_fmu, CVode rtol {args.rtol:g}: wall {cvode_wall * 1e3:9.2f} ms   "
          f"max error {cvode_error:.3e} %")
    print(f"  RK4 error <= CVODE error: {'yes' if rk4_error <= cvode_error else 'NO'} "
          f"({rk4_error:.3e} vs {cvode_error:.3e} %)")
    print(f"  CVODE wall / RK4 wall: {ratio:.1f}x (target >= {TARGET:g}x: "
          f"{'met' if ratio >= TARGET and rk4_error <= cvode_error else 'NOT met'})")
    print(f"  fmpy CVode wall / C-loop CVODE wall: {cvode_wall / c_cvode_wall:.1f}x (the same SUNDIALS 7 CVODE, "
          f"its right-hand side and root function called from C rather than from Python)")
    print(f"  whole calls from the .fmu file (unpacking, loading the binary, instantiation and freeing included): "
          f"tcpa-fmi {rk4_whole * 1e3:.2f} ms, fmpy {cvode_whole * 1e3:.2f} ms, ratio {cvode_whole / rk4_whole:.1f}x")


if __name__ == "__main__":
    main()
