"""``--tune``: minimise the summed ITAE on the FMU co-simulation under constraints; ``--robust`` on Dask.

Problem: the parameters the method designed (:data:`~tcpa_fmi.orchestration.controller_design.methods.TUNED`: Kp, Ki for
the PI kinds, lambda for the IMC, the pole pair and the real pole of the 2-DOF PID, the pair kept
conjugate) in log coordinates, starting from the method's design; objective the ITAE summed over the
amplitudes (SPEC 7); constraints

- overshoot <= ``overshoot_pct`` at every amplitude (default: 0.5 %, or the untuned design's if larger),
- Ms = peak |S| <= ``max_ms`` (default 2.0),
- peak |K S| <= ``max_ks`` (default: twice the untuned design's; without it ITAE drives Kp into the
  sensor noise),
- the sampled closed loop stable.

Method: Nelder-Mead (SciPy) on the objective with a penalty per violated constraint, and the best
*feasible* point seen is returned (never a point that violates a constraint when a feasible one was
evaluated).  Nelder-Mead needs no gradients, which the saturated, sampled responses do not have.

Robust (``robust`` distributions as ``tcpa-fmi sweep --vary`` on ``plant.*``): ``samples`` plants are
drawn with the sweep's per-sample seeds; the objective is the worst (or the ``percentile``) summed
ITAE over them, the constraints hold for the worst plant (or the percentile).  The plants are co-simulated
on Dask workers (a LocalCluster, or ``scheduler``) holding the FMUs once per worker
(:class:`~tcpa_fmi.orchestration.sweeps.execution.MasterCachePlugin`).  Finally a fresh draw of as many plants
(seed + 1) gives the pass rate of every target.
"""

from __future__ import annotations

import logging
import math
import time
import uuid
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

import control as ct
import numpy as np

from tcpa_fmi.orchestration.controller_design.margins import sampled_controller
from tcpa_fmi.orchestration.controller_design.methods import TS, TUNED, ControllerDesign
from tcpa_fmi.orchestration.controller_design.simulation import STOP_TIME, StepEvaluator, step_metrics
from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.scenario import Case
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError, draw_sample, parse_vary

logger = logging.getLogger(__name__)

DEFAULT_OVERSHOOT = 0.5
"""Overshoot bound [%] of ``--tune`` when ``--overshoot`` is not given (or the untuned design's, if larger)."""
MAX_EVALUATIONS = 90
"""Nelder-Mead evaluations (nominal); the robust mode uses two thirds of it."""
FREQUENCIES = np.logspace(-4, math.log10(math.pi / TS), 1200)
"""Frequency grid [rad/s] of the tuner's Ms and max |K S|."""


def _free(design: ControllerDesign) -> tuple[str, ...]:
    return TUNED[design.kind]


def params_of(design: ControllerDesign, x: np.ndarray) -> dict[str, Any]:
    """Controller parameters from the log coordinates ``x`` (signs of the method's design kept)."""
    values = dict(design.params)
    for name, xi in zip(_free(design), x):
        values[name] = math.copysign(math.exp(float(xi)), float(design.params[name]) or 1.0)
    if design.kind == "pid2dof":
        values["p2_re"], values["p2_im"] = values["p1_re"], -values["p1_im"]
    return values


class _Plants:
    """The sampled plants (or the nominal one) with their ZOH frequency responses, for Ms and |K S|."""

    def __init__(self, design: ControllerDesign, plants: list[dict[str, float]]):
        self.design = design
        self.values = plants
        z = np.exp(1j * FREQUENCIES * TS)
        self.z = z
        self.systems, self.responses = [], []
        for plant in plants:
            num, den = _coefficients(design, plant)
            g = ct.c2d(ct.ss(ct.tf(list(num), list(den))), TS, method="zoh")
            self.systems.append(g)
            self.responses.append(np.squeeze(g(z)))

    def loop_figures(self, params: dict[str, Any]) -> list[dict[str, float]]:
        """Ms, max |K S| and stability of K(params) with every plant."""
        k = sampled_controller(replace(self.design, params=params))
        k_resp = np.squeeze(k(self.z))
        out = []
        for g, g_resp in zip(self.systems, self.responses):
            s = 1.0 / (1.0 + k_resp * g_resp)
            poles = ct.feedback(k * g, 1).poles()
            out.append({"ms": float(np.max(np.abs(s))), "max_ks": float(np.max(np.abs(k_resp * s))),
                        "stable": bool(np.all(np.abs(poles) < 1.0))})
        return out


def _coefficients(design: ControllerDesign, plant: dict[str, float]) -> tuple[list[float], list[float]]:
    """G(s) of the design's plant with some coefficients replaced by ``plant``."""
    values = {**design.plant.values, **plant}
    if design.plant.table in ("pid2dof", "pair"):
        return [values["b0"]], [1.0, values["a1"], values["a0"]]
    n = int(values["order"])
    num = [values.get(f"b{i}", 0.0) for i in reversed(range(n))]
    while len(num) > 1 and num[0] == 0.0:
        num.pop(0)
    return num, [1.0] + [values[f"a{i}"] for i in reversed(range(n))]


def draw_plants(design: ControllerDesign, robust: tuple[str, ...], samples: int, seed: int) -> list[dict[str, float]]:
    """``samples`` plants drawn as ``tcpa-fmi sweep`` draws them (sample i from the i-th child seed)."""
    varies = tuple(parse_vary(text) for text in robust)
    for v in varies:
        if v.component != "plant" or v.parameter not in design.plant.values or v.parameter == "order":
            raise SweepOptionError("--robust", v.text, f"must vary a coefficient of the plant "
                                                       f"({', '.join(k for k in design.plant.values if k != 'order')})")
    nominal = {v.target: float(design.plant.values[v.parameter]) for v in varies}
    plants = []
    for index in range(samples):
        sample = draw_sample(varies, seed, index)
        plants.append({v.parameter: v.value(d, nominal[v.target]) for v, d in zip(varies, sample.draws)})
    return plants


def _evaluate_plants(master, cases, output: str, limits, params: dict[str, Any],
                     plants: list[dict[str, float]]) -> list[list[dict[str, float]] | None]:
    """Per plant, the per-amplitude figures of merit (None where the co-simulation failed)."""
    settings = {f"controller.{k}": v for k, v in params.items()}
    out = []
    for plant in plants:
        rows = []
        try:
            for case in cases:
                merged = {**case.settings, **settings, **{f"plant.{k}": v for k, v in plant.items()}}
                amplitude = float(case.labels["amplitude"])
                result = master.run_case(Case(case.name, case.labels, merged))
                rows.append({"amplitude": amplitude, **step_metrics(result, amplitude, output, limits)})
        except SimulationError as exc:
            logger.info("plant %s failed: %s", plant, exc)
            rows = None
        out.append(rows)
    return out


def evaluate_on_worker(job, plugin: str, output: str, limits, params: dict[str, Any],
                       plants: list[dict[str, float]]):
    """Dask task: :func:`_evaluate_plants` with the worker's cached Master for ``job``."""
    from distributed import get_worker

    cache = get_worker().plugins[plugin].cache
    return _evaluate_plants(cache.master(job), job.cases, output, limits, params, plants)


class _Runner:
    """Evaluates a candidate over the plants: in this process, or on the workers of a Dask client."""

    def __init__(self, design: ControllerDesign, amplitudes, fmu_dir: Path, stop_time: float, client=None):
        self.evaluator = StepEvaluator(design, amplitudes, fmu_dir, stop_time)
        self.client = client
        self.limits = self.evaluator._limits(design.params)
        if client is not None:
            from tcpa_fmi.orchestration.sweeps.execution import MasterCachePlugin, SweepJob, read_fmus

            scenario = self.evaluator.scenario
            self.job = SweepJob(scenario, tuple(scenario.cases()), read_fmus(scenario, fmu_dir))
            self.plugin = f"tcpa-fmi-design-{uuid.uuid4().hex[:8]}"
            client.register_plugin(MasterCachePlugin(logging.WARNING), name=self.plugin)
            self.shared = client.scatter(self.job, broadcast=True, hash=False)
            self.chunks = max(1, len(client.scheduler_info()["workers"]))

    def run(self, params: dict[str, Any], plants: list[dict[str, float]]):
        if self.client is None:
            ev = self.evaluator
            return _evaluate_plants(ev.master, ev.scenario.cases(), ev.output, self.limits, params, plants)
        size = math.ceil(len(plants) / self.chunks)
        futures = [self.client.submit(evaluate_on_worker, self.shared, self.plugin, self.evaluator.output,
                                      self.limits, params, plants[i:i + size], pure=False)
                   for i in range(0, len(plants), size)]
        return [rows for part in self.client.gather(futures) for rows in part]

    def close(self) -> None:
        self.evaluator.close()
        if self.client is not None:
            try:
                self.client.unregister_worker_plugin(self.plugin)
            except Exception as exc:  # best effort: the cluster may be closing
                logger.debug("unregistering %s failed: %s", self.plugin, exc)


def _aggregate(values: list[float], percentile: float | None) -> float:
    if any(not math.isfinite(v) for v in values) and percentile is None:
        return math.inf
    return float(np.max(values) if percentile is None else np.percentile(values, percentile))


def measure(runner: _Runner, plants: _Plants, params: dict[str, Any], percentile: float | None) -> dict[str, float]:
    """Objective and constrained figures of ``params`` over the plants (worst case or percentile)."""
    loops = plants.loop_figures(params)
    if not all(f["stable"] for f in loops):
        return {"itae": math.inf, "overshoot_pct": math.inf, "ms": math.inf, "max_ks": math.inf, "stable": False}
    per_plant = runner.run(params, plants.values)
    if any(rows is None for rows in per_plant):
        return {"itae": math.inf, "overshoot_pct": math.inf, "ms": math.inf, "max_ks": math.inf, "stable": False}
    itae = [sum(r["itae"] for r in rows) for rows in per_plant]
    over = [max(r["overshoot_pct"] for r in rows) for rows in per_plant]
    return {"itae": _aggregate(itae, percentile), "overshoot_pct": _aggregate(over, percentile),
            "ms": max(f["ms"] for f in loops), "max_ks": max(f["max_ks"] for f in loops), "stable": True}


def violation(figures: dict[str, float], bounds: dict[str, float]) -> float:
    """Summed relative excess of the constrained figures over their bounds (0: feasible)."""
    if not figures["stable"]:
        return math.inf
    total = max(0.0, figures["overshoot_pct"] - bounds["overshoot_pct"]) / max(bounds["overshoot_pct"], 0.1)
    for key in ("ms", "max_ks"):
        total += max(0.0, figures[key] / bounds[key] - 1.0)
    return total


def tune_design(design: ControllerDesign, amplitudes, fmu_dir: Path, stop_time: float = STOP_TIME,
                robust: tuple[str, ...] = (), samples: int = 16, percentile: float | None = None,
                scheduler: str | None = None, workers: int | None = None, seed: int = 1,
                on_progress: Callable[[int, float], None] | None = None,
                max_evaluations: int | None = None) -> tuple[ControllerDesign, dict[str, Any]]:
    """Tune ``design`` (see the module docstring); return the tuned design and the tuner's report.

    Parameters
    ----------
    design : ControllerDesign
        The method's design; its targets carry ``max_ms`` and ``max_ks`` (set by
        :func:`~tcpa_fmi.orchestration.controller_design.api.design`) and optionally ``overshoot_pct``.
    amplitudes : tuple of float
        Step heights [%].
    fmu_dir : Path
        Native FMUs.
    stop_time : float
        Run length [s].
    robust, samples, percentile, scheduler, workers, seed
        The robust mode (see the module docstring).
    on_progress : callable, optional
        Called with (evaluations, best feasible ITAE so far).
    max_evaluations : int, optional
        Nelder-Mead's budget (default :data:`MAX_EVALUATIONS`, two thirds of it when robust).
    """
    from scipy.optimize import minimize

    if percentile is not None and not 0 < percentile <= 100:
        raise SweepOptionError("--percentile", percentile, "must lie in (0, 100]")
    plants_values = draw_plants(design, robust, samples, seed) if robust else [{}]
    budget = max_evaluations or (MAX_EVALUATIONS if not robust else (2 * MAX_EVALUATIONS) // 3)
    started = time.perf_counter()
    client_context = None
    if robust:
        from tcpa_fmi.orchestration.sweeps.execution import dask_client

        client_context = dask_client(scheduler, workers)
    client = client_context.__enter__() if client_context is not None else None
    runner = _Runner(design, amplitudes, fmu_dir, stop_time, client)
    try:
        plants = _Plants(design, plants_values)
        x0 = np.log(np.abs(np.array([float(design.params[n]) for n in _free(design)])))
        start = measure(runner, plants, design.params, percentile)
        t = design.targets
        bounds = {"overshoot_pct": t.overshoot_pct if t.overshoot_pct is not None else
                  max(DEFAULT_OVERSHOOT, start["overshoot_pct"] if math.isfinite(start["overshoot_pct"]) else 0.0),
                  "ms": t.max_ms if t.max_ms is not None else 2.0,
                  "max_ks": t.max_ks if t.max_ks is not None else 2.0 * start["max_ks"]}
        best = {"x": x0, "figures": start, "feasible": violation(start, bounds) == 0.0}
        count = [1]

        def cost(x: np.ndarray) -> float:
            params = params_of(design, x)
            figures = measure(runner, plants, params, percentile)
            count[0] += 1
            excess = violation(figures, bounds)
            if excess == 0.0 and (not best["feasible"] or figures["itae"] < best["figures"]["itae"]):
                best.update(x=np.array(x), figures=figures, feasible=True)
            if on_progress is not None:
                on_progress(count[0], best["figures"]["itae"])
            if not math.isfinite(excess) or not math.isfinite(figures["itae"]):
                return 1e12
            return figures["itae"] * (1.0 + 20.0 * excess) + 1e3 * excess

        simplex = np.array([x0] + [x0 + 0.4 * np.eye(len(x0))[i] for i in range(len(x0))])
        outcome = minimize(cost, x0, method="Nelder-Mead",
                           options={"maxfev": budget, "xatol": 1e-3, "fatol": 1e-4, "initial_simplex": simplex})
        seconds = time.perf_counter() - started
        tuned = design.with_params(**params_of(design, best["x"]))
        report: dict[str, Any] = {
            "method": "Nelder-Mead (SciPy) on log parameters, penalised constraints, best feasible point kept",
            "parameters": list(_free(design)), "evaluations": count[0], "seconds": seconds,
            "evaluations_per_s": count[0] / seconds if seconds > 0 else math.inf,
            "message": f"{outcome.message} ({'feasible' if best['feasible'] else 'no feasible point found'})",
            "constraints": bounds, "objective_before": start["itae"], "objective_after": best["figures"]["itae"],
            "figures_before": start, "figures_after": best["figures"], "feasible": best["feasible"],
            "plants": len(plants_values),
        }
        if robust:
            report["robust"] = validate_robust(runner, design, tuned, robust, samples, seed + 1, bounds)
            report["robust"]["draws"] = list(robust)
            report["robust"]["statistic"] = "worst case" if percentile is None else f"{percentile:g}th percentile"
    finally:
        runner.close()
        if client_context is not None:
            client_context.__exit__(None, None, None)
    return tuned, report


def validate_robust(runner: _Runner, design: ControllerDesign, tuned: ControllerDesign, robust, samples: int,
                    seed: int, bounds: dict[str, float]) -> dict[str, Any]:
    """Pass rate of every target of ``tuned`` over a fresh draw of ``samples`` plants (``seed``)."""
    fresh = draw_plants(design, robust, samples, seed)
    plants = _Plants(design, fresh)
    loops = plants.loop_figures(tuned.params)
    per_plant = runner.run(tuned.params, fresh)
    passes: dict[str, list[bool]] = {"stable": [], "overshoot_pct": [], "ms": [], "max_ks": []}
    if design.targets.settling_time is not None:
        passes["settling_time_2pct_s"] = []
    itae = []
    for loop, rows in zip(loops, per_plant):
        ok = rows is not None and loop["stable"]
        passes["stable"].append(ok)
        over = max(r["overshoot_pct"] for r in rows) if ok else math.inf
        passes["overshoot_pct"].append(over <= bounds["overshoot_pct"] + 1e-9)
        passes["ms"].append(loop["ms"] <= bounds["ms"])
        passes["max_ks"].append(loop["max_ks"] <= bounds["max_ks"])
        if "settling_time_2pct_s" in passes:
            settle = max(r["settling_time_2pct_s"] for r in rows) if ok else math.inf
            passes["settling_time_2pct_s"].append(bool(settle <= design.targets.settling_time))
        itae.append(sum(r["itae"] for r in rows) if ok else math.inf)
    return {"validation_seed": seed, "validation_samples": samples,
            "pass_rates": {k: float(np.mean(v)) for k, v in passes.items()},
            "itae_median": float(np.median(itae)), "itae_worst": float(np.max(itae))}
