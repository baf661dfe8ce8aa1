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

import dataclasses
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np

from tcpa_fmi import metrics
from tcpa_fmi.metrics import Scratch
from tcpa_fmi.orchestration.controller_design.methods import TS, ControllerDesign
from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import Case, Scenario, parse_scenario

logger = logging.getLogger(__name__)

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
    from tcpa_fmi.presets import read_preset

    try:
        _, data = read_preset(design.plant.source)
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
    """Figures of merit of one step response (see the module docstring), from a run's structured array."""
    uc = "controller.u_c" in result.dtype.names
    figures = step_figures(result["time"], result[output], result["reference.r"],
                           result["controller.u_c" if uc else "controller.u"], uc, u_limits, amplitude)
    return dict(zip(METRIC_KEYS, figures))


def step_figures(t: np.ndarray, y: np.ndarray, r: np.ndarray, u: np.ndarray, u_is_demand: bool,
                 u_limits: tuple[float, float], amplitude: float, scratch: Scratch | None = None) -> list[float]:
    """The figures of merit of :data:`METRIC_KEYS` of one step response, on arrays.

    Parameters
    ----------
    t : numpy.ndarray
        Time [s], increasing.
    y, r : numpy.ndarray
        Output and reference [%].
    u : numpy.ndarray
        The controller's demand u_c (``u_is_demand``: saturated where outside ``u_limits``) or its applied u
        (saturated where at a limit).
    u_limits : tuple of float
        (u_min, u_max) of the controller.
    amplitude : float
        Step height [%].
    scratch : Scratch, optional
        Buffers for the error arrays (:class:`tcpa_fmi.metrics.Scratch`), reused run after run.
    """
    k = int(np.searchsorted(t, STEP_TIME - 1e-12, "left"))  # the samples with t >= t_s
    ta, ya = t[k:], y[k:]
    window = metrics.Window(ta, ya, r[k:], scratch)
    err = window.abs_error
    n = len(ta)
    weighted = np.subtract(ta, STEP_TIME, out=None if scratch is None else scratch.array("itae_time", n))
    np.multiply(weighted, err, out=weighted)
    pairs = np.add(weighted[1:], weighted[:-1], out=None if scratch is None else scratch.array("itae_pairs", n - 1))
    np.multiply(pairs, 0.5, out=pairs)
    h = float(t[1] - t[0])
    ua = u[k:-1]  # every interval [t_i, t_i+1) after t_s
    if u_is_demand:
        saturated = np.count_nonzero(ua > u_limits[1] + 1e-9) + np.count_nonzero(ua < u_limits[0] - 1e-9)
    else:
        saturated = np.count_nonzero(ua >= u_limits[1] - 1e-9) + np.count_nonzero(ua <= u_limits[0] + 1e-9)
    return [metrics.ON_WINDOW["overshoot_pct"](window), metrics.ON_WINDOW["rise_time_s"](window),
            metrics._settling_time_s(window, band=0.02), float(abs(amplitude - y[-1])), float(saturated * h),
            float(np.sum(pairs) * h)]


class StepRunner:
    """The step cases of one scenario run for any controller and plant values, to their figures of merit.

    Each case's plan is made once (:meth:`Master.plan`); a run replaces the given start values in it (the
    plan :meth:`Master.plan` would make with them), records only the signals the figures read, into one
    buffer, and computes the figures there (:func:`step_figures`, its error arrays in one
    :class:`~tcpa_fmi.metrics.Scratch`).  The Master's FMUs are reset between runs, never instantiated again.

    Parameters
    ----------
    master : Master
        Of a :func:`step_scenario` (its ``record`` holds u and, for the PI kinds, u_c).
    u_limits : tuple of float
        (u_min, u_max) of the controller (:meth:`StepEvaluator.limits`).
    """

    def __init__(self, master: Master, u_limits: tuple[float, float]):
        self.master = master
        scenario = master.scenario
        self.cases = tuple(scenario.cases())
        self.amplitudes = tuple(float(c.labels["amplitude"]) for c in self.cases)
        self.output = scenario.metrics[0].output
        self.u_is_demand = "controller.u_c" in scenario.record
        self.signals = (self.output, "reference.r", "controller.u_c" if self.u_is_demand else "controller.u")
        self.u_limits = u_limits
        self._templates: dict[str, tuple[Any, dict[str, tuple[int, int]]]] = {}
        self._rows: np.ndarray | None = None
        self._scratch = Scratch()
        n_steps = int(round((scenario.stop_time - scenario.start_time) / scenario.step_size))
        self.steps_per_run = n_steps
        """Communication steps of one run."""

    def _plan(self, case: Case, values: dict[str, float]):
        template = self._templates.get(case.name)
        if template is None or set(template[1]) != set(values):
            plan = self.master.plan(Case(case.name, case.labels, {**case.settings, **values}))
            outputs = {o.name: o for o in plan.outputs}
            plan = dataclasses.replace(plan, outputs=tuple(outputs[name] for name in self.signals))
            places = {}
            for target in values:
                component, parameter = target.split(".")
                c = next(c for c, entry in enumerate(plan.components) if entry.name == component)
                places[target] = (c, next(i for i, s in enumerate(plan.components[c].starts)
                                          if s.variable == parameter))
            self._templates[case.name] = template = (plan, places)
            return plan
        plan, places = template
        components = list(plan.components)
        changed: dict[int, list] = {}
        for target, value in values.items():
            c, i = places[target]
            starts = changed.setdefault(c, list(components[c].starts))
            starts[i] = dataclasses.replace(starts[i], value=value)
        for c, starts in changed.items():
            components[c] = dataclasses.replace(components[c], starts=tuple(starts))
        return dataclasses.replace(plan, components=tuple(components))

    def run(self, case_index: int, values: dict[str, float]) -> list[float]:
        """The figures (:data:`METRIC_KEYS` order) of case ``case_index`` with the start values ``values``
        (``component.parameter -> value``).

        Raises
        ------
        SimulationError
            If the run fails (the Master resets the FMUs at the next run).
        """
        case = self.cases[case_index]
        if self._rows is None:
            self._rows = np.empty((self.steps_per_run + 1, len(self.signals)), dtype=np.float64)
        time, rows = self.master.run_plan(self._plan(case, values), rows=self._rows)
        return step_figures(time, rows[:, 0], rows[:, 1], rows[:, 2], self.u_is_demand, self.u_limits,
                            self.amplitudes[case_index], self._scratch)

    def run_many(self, params: dict[str, Any],
                 runs: list[tuple[dict[str, float], int]]) -> tuple[np.ndarray, np.ndarray]:
        """Figures of every (plant values, case index) of ``runs`` with the controller ``params``.

        Returns
        -------
        figures : numpy.ndarray
            float64, one row per run, one column per :data:`METRIC_KEYS` (NaN for a failed run).
        failed : numpy.ndarray
            bool, per run: the co-simulation raised :class:`SimulationError`.
        """
        # the Real parameters (the tuned ones among them); the others are the scenario's, in every plan
        controller = {f"controller.{k}": v for k, v in params.items() if isinstance(v, float)}
        out = np.full((len(runs), len(METRIC_KEYS)), np.nan)
        failed = np.zeros(len(runs), dtype=bool)
        for n, (plant, case_index) in enumerate(runs):
            values = {**controller, **{f"plant.{k}": float(v) for k, v in plant.items()}}
            try:
                out[n] = self.run(case_index, values)
            except SimulationError as exc:
                logger.info("plant %s, case %s failed: %s", plant, self.cases[case_index].name, exc)
                failed[n] = True
        return out, failed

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
        limits = self.limits({**self.design.params, **(params or {})})
        return [{"amplitude": a, **step_metrics(res, a, self.output, limits)}
                for a, res in self.responses(params, plant)]

    def limits(self, params: dict[str, Any]) -> tuple[float, float]:
        """(u_min, u_max) of the controller with ``params`` (-v_max, v_max for pid2dof)."""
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
