"""The closed loop co-simulated with the FMUs: step responses and their figures of merit (SPEC 7).

A verification scenario is built as data (:func:`step_scenario`, the same
structure as ``orchestration/scenarios/ch3_2_step.toml``): a Reference step to
A at ``step_time``, the controller FMU with the designed parameters, the
plant FMU with the design's plant (``TcpaPlant``; for ``pid2dof`` the
antagonistic pair of ``ch4_2_2dof``: two ``TcpaForce`` and the
``AntagonisticMechanics`` of the plant preset; the bench ``TcpaLabPlant`` for
the virtual bench).  :class:`StepEvaluator` keeps one
:class:`~tcpa_fmi.orchestration.master.Master` (the native loop) and runs a case per
amplitude for any controller parameters, so the tuner pays the FMU loading once.

Figures of merit per amplitude A (step at t_s, run to T):

- ``overshoot_pct``: (max y - A)/A 100;
- ``rise_time_s``: 10 -> 90 % of A;
- ``settling_time_2pct_s``: from t_s until |y - A| stays within 2 % of A;
- ``steady_state_error``: |A - y(T)| [%];
- ``saturation_time_s``: time with u_c outside [u_min, u_max] (the applied u saturated);
- ``itae``: integral from t_s to T of (t - t_s) |r - y| dt [% s^2].
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from tcpa_fmi.orchestration.controller_design.methods import TS, ControllerDesign
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import Case, Scenario, parse_scenario
from tcpa_fmi import metrics

STEP_TIME = 1.0
"""Step time t_s [s] (SPEC 7)."""
STOP_TIME = 20.0
"""Run length T [s] (SPEC 7)."""
METRIC_KEYS = ("overshoot_pct", "rise_time_s", "settling_time_2pct_s", "steady_state_error", "saturation_time_s",
               "itae")


def plant_parameters(values: dict[str, Any]) -> dict[str, Any]:
    """TcpaPlant parameters (order, a0..a2, b0..b2, y0) from a ``[plant]`` table's values."""
    order = int(values["order"])
    out: dict[str, Any] = {"order": order, "y0": 0.0}
    for i in range(3):
        out[f"a{i}"] = float(values.get(f"a{i}", 0.0)) if i < order else 0.0
        out[f"b{i}"] = float(values.get(f"b{i}", 0.0)) if i < order else 0.0
    return out


def pair_preset(design: ControllerDesign) -> str:
    """The preset of the antagonistic pair's FMUs: the plant's own when it has ``[force]`` and ``[mechanics]``,
    else ``ch4_2`` (the verification then runs the design on the thesis's pair)."""
    from tcpa_fmi.errors import PresetError
    from tcpa_fmi.presets import _read

    try:
        _, data = _read(design.plant.source)
    except PresetError:
        return "ch4_2"
    return design.plant.source if isinstance(data.get("force"), dict) and isinstance(data.get("mechanics"), dict) \
        else "ch4_2"


def step_scenario(design: ControllerDesign, amplitudes: tuple[float, ...], stop_time: float = STOP_TIME,
                  bench: str | None = None) -> Scenario:
    """The verification scenario of ``design``: one case per amplitude [%].

    Parameters
    ----------
    design : ControllerDesign
    amplitudes : tuple of float
        Step heights [%].
    stop_time : float
        Run length [s].
    bench : str, optional
        A ``lab_*`` preset: run on the virtual bench (``TcpaLabPlant``) instead of the model.
    """
    params = {k: v for k, v in design.params.items()}
    components: dict[str, Any] = {
        "reference": {"fmu": "Reference", "preset": "ch3_2",
                      "parameters": {"kind": "step", "start_time": STEP_TIME, "offset": 0.0}},
        "controller": {"fmu": design.fmu, "parameters": params},
    }
    if design.kind == "pid2dof":
        preset = pair_preset(design)
        components.update({"force1": {"fmu": "TcpaForce", "preset": preset},
                           "force2": {"fmu": "TcpaForce", "preset": preset},
                           "mechanics": {"fmu": "AntagonisticMechanics", "preset": preset}})
        connections = [["reference.r", "controller.r"], ["mechanics.y", "controller.y"],
                       ["controller.v1", "force1.v"], ["controller.v2", "force2.v"],
                       ["force1.f", "mechanics.f1"], ["force2.f", "mechanics.f2"]]
        output = "mechanics.y"
        record = ["controller.u"]
    else:
        if bench is not None:
            components["plant"] = {"fmu": "TcpaLabPlant", "preset": bench}
        else:
            components["plant"] = {"fmu": "TcpaPlant", "parameters": plant_parameters(design.plant.values)}
        connections = [["reference.r", "controller.r"], ["plant.y", "controller.y"], ["controller.v", "plant.v"]]
        output = "plant.y"
        record = ["controller.u", "controller.u_c"]
    data = {
        "id": f"design_{design.kind}", "title": f"verification of the {design.kind} design",
        "stop_time": float(stop_time), "step_size": TS, "components": components, "connections": connections,
        "record": record, "axes": {"amplitude": {"parameter": "reference.amplitude", "values": list(amplitudes)}},
        "metrics": {"output": output, "reference": "reference.r", "window": [0.0, float(stop_time)]},
    }
    return parse_scenario(Path(f"<design of {design.kind} for {design.plant.source}>"), data)


def step_metrics(result: np.ndarray, amplitude: float, output: str, u_limits: tuple[float, float]) -> dict[str, float]:
    """Figures of merit of one step response (see the module docstring)."""
    t = result["time"]
    y = result[output]
    r = result["reference.r"]
    after = t >= STEP_TIME - 1e-12
    ta, ya, ra = t[after], y[after], r[after]
    err = np.abs(ra - ya)
    if "controller.u_c" in result.dtype.names:
        u_c = result["controller.u_c"][after]
        saturated = (u_c > u_limits[1] + 1e-9) | (u_c < u_limits[0] - 1e-9)
    else:
        u = result["controller.u"][after]
        saturated = (u >= u_limits[1] - 1e-9) | (u <= u_limits[0] + 1e-9)
    h = float(t[1] - t[0])
    weighted = (ta - STEP_TIME) * err
    return {
        "overshoot_pct": metrics.overshoot_pct(ta, ya, ra),
        "rise_time_s": metrics.rise_time_s(ta, ya, ra),
        "settling_time_2pct_s": metrics.settling_time_s(ta, ya, ra, band=0.02),
        "steady_state_error": float(abs(amplitude - y[-1])),
        "saturation_time_s": float(np.count_nonzero(saturated[:-1]) * h),
        "itae": float(np.sum(0.5 * (weighted[1:] + weighted[:-1])) * h),
    }


class StepEvaluator:
    """Co-simulate step responses of one design's structure for any of its parameter values.

    Parameters
    ----------
    design : ControllerDesign
        Structure (FMUs, plant) and nominal parameters.
    amplitudes : tuple of float
        Step heights [%].
    fmu_dir : Path
        Folder of the built (native-flavor) FMUs.
    stop_time : float
        Run length [s].
    bench : str, optional
        Virtual-bench preset (see :func:`step_scenario`).

    Use as a context manager (it holds the FMUs).
    """

    def __init__(self, design: ControllerDesign, amplitudes: tuple[float, ...], fmu_dir: Path,
                 stop_time: float = STOP_TIME, bench: str | None = None):
        self.design = design
        self.amplitudes = tuple(float(a) for a in amplitudes)
        self.scenario = step_scenario(design, self.amplitudes, stop_time, bench)
        self.output = self.scenario.metrics[0].output
        self.master = Master(self.scenario, Path(fmu_dir))
        self.evaluations = 0

    def responses(self, params: dict[str, Any] | None = None,
                  plant: dict[str, Any] | None = None) -> list[tuple[float, np.ndarray]]:
        """(amplitude, result array) per amplitude, with ``params`` replacing controller values and
        ``plant`` plant values."""
        settings = {f"controller.{k}": v for k, v in (params or {}).items()}
        settings.update({f"plant.{k}": v for k, v in (plant or {}).items()})
        out = []
        for case in self.scenario.cases():
            merged = Case(case.name, case.labels, {**case.settings, **settings})
            out.append((float(case.labels["amplitude"]), self.master.run_case(merged)))
        self.evaluations += 1
        return out

    def evaluate(self, params: dict[str, Any] | None = None,
                 plant: dict[str, Any] | None = None) -> list[dict[str, float]]:
        """Figures of merit per amplitude (``amplitude`` key included)."""
        limits = self._limits({**self.design.params, **(params or {})})
        return [{"amplitude": a, **step_metrics(res, a, self.output, limits)}
                for a, res in self.responses(params, plant)]

    def _limits(self, params: dict[str, Any]) -> tuple[float, float]:
        if "v_max" in params:
            return -float(params["v_max"]), float(params["v_max"])
        return float(params.get("u_min", 0.0)), float(params.get("u_max", 100.0))

    def close(self) -> None:
        self.master.close()

    def __enter__(self) -> "StepEvaluator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def itae_sum(rows: list[dict[str, float]]) -> float:
    """Summed ITAE over the amplitudes [% s^2]."""
    return float(sum(r["itae"] for r in rows))


def worst(rows: list[dict[str, float]], key: str) -> float:
    """Largest value of ``key`` over the amplitudes (NaN counts as infinite: never settled)."""
    values = [r[key] for r in rows]
    return math.inf if any(not math.isfinite(v) for v in values) else float(max(values))
