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
drawn with the sweep's per-sample seeds, plus the corners of the parameter box (:func:`box_corners`,
unless ``corners`` is false); the objective is the worst (or the ``percentile``) summed ITAE over them, the
constraints hold for the worst plant (or the percentile).  An evaluation (every plant x amplitude of one
candidate) runs as one batch per Dask worker (a LocalCluster, or ``scheduler``) on the worker's
:class:`~tcpa_fmi.orchestration.controller_design.simulation.StepRunner` (:class:`DesignWorkerPlugin`:
FMUs loaded once, reset between runs, figures of merit computed there, the worker profiler paused); Ms,
|K S| and stability of all plants are computed on the client at once (:class:`PlantSet`).  Finally a
fresh draw of ``validate`` plants (seed + 1) gives every target's pass rate, its one-sided
Clopper-Pearson lower bound (:func:`pass_rate_lower_bound`) and the worst plant
(:func:`validate_robust`); the report names the plants the scenario approach asks for
(:func:`scenario_samples`).
"""

from __future__ import annotations

import itertools
import logging
import math
import threading
import time
import uuid
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from tcpa_fmi.orchestration.controller_design.margins import sampled_controller
from tcpa_fmi.orchestration.controller_design.methods import TS, TUNED, ControllerDesign
from tcpa_fmi.orchestration.controller_design.simulation import METRIC_KEYS, STOP_TIME, StepEvaluator, StepRunner
from tcpa_fmi.orchestration.sweeps.execution import MasterCachePlugin, PauseProfiler, SweepJob, read_fmus
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError, Vary, draw_sample, parse_vary

logger = logging.getLogger(__name__)

DEFAULT_OVERSHOOT = 0.5
"""Overshoot bound [%] of ``--tune`` when ``--overshoot`` is not given (or the untuned design's, if larger)."""
MAX_EVALUATIONS = 90
"""Nelder-Mead evaluations (nominal); the robust mode uses two thirds of it."""
VALIDATE = 1000
"""Plants of the robust mode's validation draw (``--validate``)."""
CONFIDENCE = 0.95
"""Level of the validation's Clopper-Pearson lower bounds (``--confidence``)."""
PASS_RATE = 0.95
"""The pass rate every target's lower bound must reach (``--pass-rate``)."""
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


def _varies(design: ControllerDesign, robust: tuple[str, ...]) -> tuple[Vary, ...]:
    """The ``--robust`` distributions, each checked to vary a coefficient of the design's TcpaPlant."""
    if design.kind == "pid2dof":
        raise SweepOptionError("--robust", " ".join(robust), "varies the TcpaPlant's coefficients; the pid2dof "
                                                             "loop runs the antagonistic pair, which has none")
    varies = tuple(parse_vary(text) for text in robust)
    for v in varies:
        if v.component != "plant" or v.parameter not in design.plant.values or v.parameter == "order":
            raise SweepOptionError("--robust", v.text, f"must vary a coefficient of the plant "
                                                       f"({', '.join(k for k in design.plant.values if k != 'order')})")
    return varies


def draw_plants(design: ControllerDesign, robust: tuple[str, ...], samples: int, seed: int) -> list[dict[str, float]]:
    """``samples`` plants drawn as ``tcpa-fmi sweep`` draws them (sample i from the i-th child seed)."""
    varies = _varies(design, robust)
    nominal = {v.target: float(design.plant.values[v.parameter]) for v in varies}
    plants = []
    for index in range(samples):
        sample = draw_sample(varies, seed, index)
        plants.append({v.parameter: v.value(d, nominal[v.target]) for v, d in zip(varies, sample.draws)})
    return plants


def box_corners(design: ControllerDesign, robust: tuple[str, ...]) -> list[dict[str, float]]:
    """The corners of the parameter box: every ``pct:``/``uniform:`` range's two ends combined (a ``normal:``
    parameter at its mean); none when no range is bounded."""
    varies = _varies(design, robust)
    ends = []
    for v in varies:
        nominal = float(design.plant.values[v.parameter])
        if v.kind == "pct":
            p = v.args[0] / 100.0
            ends.append((nominal * (1.0 - p), nominal * (1.0 + p)))
        elif v.kind == "uniform":
            ends.append(tuple(v.args))
        else:
            ends.append((v.args[0],))
    if all(len(e) == 1 for e in ends):
        return []
    return [{v.parameter: value for v, value in zip(varies, corner)} for corner in itertools.product(*ends)]


def scenario_samples(pass_rate: float, confidence: float, design_variables: int) -> int:
    """Plants the scenario approach asks for (Campi and Garatti): N >= (2/eps)(ln(1/beta) + d) with
    eps = 1 - ``pass_rate``, beta = 1 - ``confidence``, d = ``design_variables``.

    An indication only: the bound holds for convex programs, which this tuning is not.
    """
    eps, beta = 1.0 - pass_rate, 1.0 - confidence
    return math.ceil(2.0 / eps * (math.log(1.0 / beta) + design_variables))


def pass_rate_lower_bound(passed: int, count: int, confidence: float) -> float:
    """One-sided Clopper-Pearson lower bound of a pass rate of ``passed`` in ``count`` at ``confidence``
    (SciPy's ``binomtest(passed, count, alternative="greater").proportion_ci(method="exact")``)."""
    from scipy.stats import binomtest

    return float(binomtest(passed, count, alternative="greater").proportion_ci(confidence_level=confidence,
                                                                             method="exact").low)


def _expm(m: np.ndarray) -> np.ndarray:
    """exp of each matrix of a stack (P, n, n): Taylor series of degree 18 after scaling, then squaring."""
    norm = float(np.max(np.sum(np.abs(m), axis=-1))) if m.size else 0.0
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0 else 0
    x = m / 2.0 ** squarings
    result = np.broadcast_to(np.eye(m.shape[-1]), m.shape).copy()
    term = result.copy()
    for k in range(1, 19):
        term = term @ x / k
        result += term
    for _ in range(squarings):
        result = result @ result
    return result


def _charpoly(m: np.ndarray) -> np.ndarray:
    """Monic characteristic polynomials (P, n + 1), descending powers, of a stack (P, n, n) (Faddeev-LeVerrier)."""
    count, n, _ = m.shape
    c = np.zeros((count, n + 1))
    c[:, 0] = 1.0
    power = np.zeros_like(m)
    eye = np.eye(n)
    for k in range(1, n + 1):
        power = m @ (power + c[:, k - 1, None, None] * eye)
        c[:, k] = -np.trace(power, axis1=1, axis2=2) / k
    return c


def _horner(c: np.ndarray, z: np.ndarray) -> np.ndarray:
    out = np.zeros((c.shape[0], z.size), dtype=complex)
    for k in range(c.shape[1]):
        out = out * z + c[:, k, None]
    return out


class PlantSet:
    """The sampled plants (or the nominal one) sampled with a ZOH at Ts, for Ms, |K S| and stability, vectorised.

    Every plant G(s) = num/den (:func:`_coefficients`) in controllable canonical form (A, B, C), its ZOH
    (Ad, Bd) from one matrix exponential of [[A, B], [0, 0]] Ts for the whole stack, and its frequency
    response G(z) = num_d(z)/den_d(z) on :data:`FREQUENCIES` (den_d the characteristic polynomial of Ad,
    num_d that of Ad - Bd C minus den_d).  A controller K(z) is evaluated once per candidate
    (:meth:`loop_figures`); the closed loops' poles are the eigenvalues of their state matrices, stacked.
    """

    def __init__(self, design: ControllerDesign, plants: list[dict[str, float]]):
        self.design = design
        self.values = plants
        self.z = np.exp(1j * FREQUENCIES * TS)
        pairs = [_coefficients(design, plant) for plant in plants]
        n = len(pairs[0][1]) - 1
        count = len(plants)
        den = np.array([d for _, d in pairs], dtype=float)
        num = np.zeros((count, n))
        for i, (b, _) in enumerate(pairs):
            num[i, n - len(b):] = b
        a = np.zeros((count, n, n))
        a[:, 0, :] = -den[:, 1:]
        if n > 1:
            a[:, 1:, :-1] = np.eye(n - 1)
        augmented = np.zeros((count, n + 1, n + 1))
        augmented[:, :n, :n] = a * TS
        augmented[:, 0, n] = TS
        e = _expm(augmented)
        self.ad, self.bd, self.c = e[:, :n, :n], e[:, :n, n:], num[:, None, :]
        den_d = _charpoly(self.ad)
        num_d = _charpoly(self.ad - self.bd @ self.c) - den_d
        self.responses = _horner(num_d, self.z) / _horner(den_d, self.z)

    def loop_figures(self, params: dict[str, Any]) -> dict[str, np.ndarray]:
        """Per plant, with K(params): ``ms`` (peak |S|), ``max_ks`` (peak |K S|), ``radius`` (largest
        |closed-loop pole|) and ``stable`` (radius < 1)."""
        k = sampled_controller(replace(self.design, params=params))
        ak, bk, ck, dk = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (k.A, k.B, k.C, k.D))
        m = ak.shape[0] if ak.size else 0
        if m:
            resolvent = np.linalg.solve(self.z[:, None, None] * np.eye(m) - ak, np.broadcast_to(bk, (len(self.z), m, 1)))
            k_resp = (ck @ resolvent)[:, 0, 0] + dk[0, 0]
        else:
            k_resp = np.full(len(self.z), dk[0, 0], dtype=complex)
        s = 1.0 / (1.0 + k_resp * self.responses)
        count, n, _ = self.ad.shape
        closed = np.zeros((count, n + m, n + m))
        closed[:, :n, :n] = self.ad - dk[0, 0] * self.bd @ self.c
        if m:
            closed[:, :n, n:] = self.bd @ ck
            closed[:, n:, :n] = -bk[None] @ self.c
            closed[:, n:, n:] = ak
        radius = np.max(np.abs(np.linalg.eigvals(closed)), axis=1)
        return {"ms": np.max(np.abs(s), axis=1), "max_ks": np.max(np.abs(k_resp * s), axis=1),
                "radius": radius, "stable": radius < 1.0}


class DesignWorkerPlugin(MasterCachePlugin):
    """A dask worker plugin holding the worker's Masters (:class:`MasterCachePlugin`) and, per job and thread,
    the :class:`~tcpa_fmi.orchestration.controller_design.simulation.StepRunner` on its Master."""

    def setup(self, worker) -> None:
        super().setup(worker)
        self.runners: dict[tuple[str, int], StepRunner] = {}

    def runner(self, job: SweepJob, u_limits: tuple[float, float]) -> StepRunner:
        """The calling thread's runner of ``job``, created (FMUs loaded) on first use."""
        key = (job.key, threading.get_ident())
        if key not in self.runners:
            self.runners[key] = StepRunner(self.cache.master(job), u_limits)
        return self.runners[key]


def _plugin(name: str) -> DesignWorkerPlugin:
    from distributed import get_worker

    try:
        return get_worker().plugins[name]
    except KeyError:
        raise RuntimeError(f"worker plugin {name!r} is not registered on this worker") from None


def load_on_worker(job: SweepJob, plugin: str, u_limits: tuple[float, float]) -> None:
    """Dask task: load ``job``'s FMUs into the worker's runner (what its first evaluation would do)."""
    _plugin(plugin).runner(job, u_limits)


def evaluate_on_worker(job: SweepJob, plugin: str, u_limits: tuple[float, float], params: dict[str, Any],
                       runs: list[tuple[dict[str, float], int]]) -> tuple[np.ndarray, np.ndarray]:
    """Dask task: :meth:`StepRunner.run_many` of ``runs`` on the worker's runner for ``job``."""
    return _plugin(plugin).runner(job, u_limits).run_many(params, runs)


class _Runner:
    """Evaluates a candidate over the plants: in this process, or as one batch per worker of a Dask client.

    Attributes
    ----------
    start_up : float
        Wall time [s] of registering the plugins, shipping the FMUs and loading them on every worker.
    runs : int
        Runs co-simulated so far (each :attr:`steps_per_run` steps).
    """

    def __init__(self, design: ControllerDesign, amplitudes, fmu_dir: Path, stop_time: float, client=None):
        self.evaluator = StepEvaluator(design, amplitudes, fmu_dir, stop_time)
        self.limits = self.evaluator.limits(design.params)
        self.local = StepRunner(self.evaluator.master, self.limits)
        self.cases = len(self.local.cases)
        self.steps_per_run = self.local.steps_per_run
        self.client = client
        self.start_up = 0.0
        self.runs = 0
        if client is not None:
            from distributed import wait

            began = time.perf_counter()
            scenario = self.evaluator.scenario
            self.job = SweepJob(scenario, tuple(scenario.cases()), read_fmus(scenario, fmu_dir))
            self.plugin = f"tcpa-fmi-design-{uuid.uuid4().hex[:8]}"
            client.register_plugin(DesignWorkerPlugin(logging.WARNING), name=self.plugin)
            client.register_plugin(PauseProfiler(), name=f"{self.plugin}-pause-profiler")
            self.shared = client.scatter(self.job, broadcast=True, hash=False)
            self.workers = list(client.scheduler_info()["workers"])
            loads = [client.submit(load_on_worker, self.shared, self.plugin, self.limits, workers=[address],
                                   allow_other_workers=True, pure=False) for address in self.workers]
            wait(loads)
            for load in loads:
                load.result()
            self.start_up = time.perf_counter() - began

    def run(self, params: dict[str, Any], plants: list[dict[str, float]],
            batches_per_worker: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Figures (plants, amplitudes, :data:`METRIC_KEYS`) and failed (plants,) of ``params`` on ``plants``."""
        runs = [(plant, case) for plant in plants for case in range(self.cases)]
        self.runs += len(runs)
        if self.client is None:
            figures, failed = self.local.run_many(params, runs)
        else:
            parts = min(len(runs), batches_per_worker * len(self.workers))
            bounds = np.linspace(0, len(runs), parts + 1).round().astype(int)
            futures = [self.client.submit(evaluate_on_worker, self.shared, self.plugin, self.limits, params,
                                          runs[lo:hi], workers=[self.workers[i % len(self.workers)]],
                                          allow_other_workers=True, pure=False)
                       for i, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:]))]
            results = self.client.gather(futures)
            figures = np.concatenate([f for f, _ in results])
            failed = np.concatenate([f for _, f in results])
        return (figures.reshape(len(plants), self.cases, len(METRIC_KEYS)),
                failed.reshape(len(plants), self.cases).any(axis=1))

    def close(self) -> None:
        self.evaluator.close()
        if self.client is not None:
            for name in (self.plugin, f"{self.plugin}-pause-profiler"):
                try:
                    self.client.unregister_worker_plugin(name)
                except Exception as exc:  # best effort: the cluster may be closing
                    logger.debug("unregistering %s failed: %s", name, exc)


ITAE, OVERSHOOT, SETTLING = (METRIC_KEYS.index(k) for k in ("itae", "overshoot_pct", "settling_time_2pct_s"))


def _aggregate(values: np.ndarray, percentile: float | None) -> float:
    if percentile is None:
        return math.inf if not np.all(np.isfinite(values)) else float(np.max(values))
    return float(np.percentile(values, percentile))


UNSTABLE = {"itae": math.inf, "overshoot_pct": math.inf, "ms": math.inf, "max_ks": math.inf, "stable": False}


def measure(runner: _Runner, plants: PlantSet, params: dict[str, Any], percentile: float | None) -> dict[str, Any]:
    """Objective and constrained figures of ``params`` over the plants (worst case or percentile)."""
    loops = plants.loop_figures(params)
    if not loops["stable"].all():
        return dict(UNSTABLE)
    figures, failed = runner.run(params, plants.values)
    if failed.any():
        return dict(UNSTABLE)
    itae = figures[:, :, ITAE].sum(axis=1)
    over = figures[:, :, OVERSHOOT].max(axis=1)
    return {"itae": _aggregate(itae, percentile), "overshoot_pct": _aggregate(over, percentile),
            "ms": float(loops["ms"].max()), "max_ks": float(loops["max_ks"].max()), "stable": True}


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
                max_evaluations: int | None = None, corners: bool = True, validate: int = VALIDATE,
                confidence: float = CONFIDENCE, pass_rate: float = PASS_RATE) -> tuple[ControllerDesign, dict[str, Any]]:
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
        The robust mode (see the module docstring): distributions, plants drawn, the statistic, the cluster.
    on_progress : callable, optional
        Called with (evaluations, best feasible ITAE so far).
    max_evaluations : int, optional
        Nelder-Mead's budget (default :data:`MAX_EVALUATIONS`, two thirds of it when robust).
    corners : bool
        Robust: train on the corners of the parameter box too (:func:`box_corners`).
    validate : int
        Robust: plants of the fresh validation draw (seed + 1).
    confidence, pass_rate : float
        Robust: level of the Clopper-Pearson lower bounds, and the pass rate each bound must reach.

    Returns
    -------
    tuned : ControllerDesign
    report : dict
        Evaluations, timing (``start_up_s`` apart from ``seconds``), steps, constraints, figures before and
        after; robust: ``robust`` (:func:`validate_robust`, the training set and the scenario approach's N).
    """
    from scipy.optimize import minimize

    if percentile is not None and not 0 < percentile <= 100:
        raise SweepOptionError("--percentile", percentile, "must lie in (0, 100]")
    drawn = draw_plants(design, robust, samples, seed) if robust else [{}]
    box = box_corners(design, robust) if robust and corners else []
    training = drawn + box
    budget = max_evaluations or (MAX_EVALUATIONS if not robust else (2 * MAX_EVALUATIONS) // 3)
    client_context = None
    if robust:
        from tcpa_fmi.orchestration.sweeps.execution import dask_client

        client_context = dask_client(scheduler, workers)
    began = time.perf_counter()
    client = client_context.__enter__() if client_context is not None else None
    try:
        runner = _Runner(design, amplitudes, fmu_dir, stop_time, client)
        start_up = time.perf_counter() - began
        started = time.perf_counter()
        try:
            plants = PlantSet(design, training)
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
                "start_up_s": start_up + runner.start_up, "steps": runner.runs * runner.steps_per_run,
                "steps_per_s": runner.runs * runner.steps_per_run / seconds if seconds > 0 else math.inf,
                "message": f"{outcome.message} ({'feasible' if best['feasible'] else 'no feasible point found'})",
                "constraints": bounds, "objective_before": start["itae"], "objective_after": best["figures"]["itae"],
                "figures_before": start, "figures_after": best["figures"], "feasible": best["feasible"],
                "plants": len(training),
            }
            if robust:
                runs_before = runner.runs
                validated = time.perf_counter()
                report["robust"] = validate_robust(runner, design, tuned, robust, validate, seed + 1, bounds,
                                                   confidence, pass_rate)
                elapsed = time.perf_counter() - validated
                steps = (runner.runs - runs_before) * runner.steps_per_run
                report["robust"].update(
                    draws=list(robust), statistic="worst case" if percentile is None else f"{percentile:g}th percentile",
                    training={"seed": seed, "drawn": len(drawn), "corners": len(box), "plants": len(training)},
                    scenario_samples=scenario_samples(pass_rate, confidence, len(_free(design))),
                    design_variables=len(_free(design)), seconds=elapsed, steps=steps,
                    steps_per_s=steps / elapsed if elapsed > 0 else math.inf)
        finally:
            runner.close()
    finally:
        if client_context is not None:
            client_context.__exit__(None, None, None)
    return tuned, report


def validate_robust(runner: _Runner, design: ControllerDesign, tuned: ControllerDesign, robust, samples: int,
                    seed: int, bounds: dict[str, float], confidence: float = CONFIDENCE,
                    pass_rate: float = PASS_RATE) -> dict[str, Any]:
    """Every target of ``tuned`` over a fresh draw of ``samples`` plants (``seed``).

    Returns
    -------
    dict
        ``validation_seed``, ``validation_samples``, ``confidence``, ``pass_rate``, ``pass_rates``
        (target -> share passed), ``targets`` (target -> ``bound``, ``passed``, ``count``, ``pass_rate``,
        ``lower_bound`` (one-sided Clopper-Pearson at ``confidence``), ``worst`` (the worst metric; for
        ``stable`` the largest |closed-loop pole|) and ``worst_plant`` (its coefficients)), ``failed`` (the
        targets whose lower bound is below ``pass_rate``), ``plants`` (the draw), ``itae_median``,
        ``itae_worst``.
    """
    fresh = draw_plants(design, robust, samples, seed)
    loops = PlantSet(design, fresh).loop_figures(tuned.params)
    figures, failed = runner.run(tuned.params, fresh, batches_per_worker=4)
    ran = ~failed
    worst_over = np.where(ran, np.nanmax(np.where(np.isnan(figures[:, :, OVERSHOOT]), np.inf,
                                                  figures[:, :, OVERSHOOT]), axis=1), np.inf)
    metric: dict[str, tuple[np.ndarray, np.ndarray, float]] = {
        "stable": (np.where(ran, loops["radius"], np.inf), ran & loops["stable"], 1.0),
        "overshoot_pct": (worst_over, worst_over <= bounds["overshoot_pct"] + 1e-9, bounds["overshoot_pct"]),
        "ms": (loops["ms"], loops["ms"] <= bounds["ms"], bounds["ms"]),
        "max_ks": (loops["max_ks"], loops["max_ks"] <= bounds["max_ks"], bounds["max_ks"]),
    }
    if design.targets.settling_time is not None:
        settle = figures[:, :, SETTLING]
        settle = np.where(ran, np.max(np.where(np.isfinite(settle), settle, np.inf), axis=1), np.inf)
        metric["settling_time_2pct_s"] = (settle, settle <= design.targets.settling_time, design.targets.settling_time)
    targets = {}
    for name, (values, passes, bound) in metric.items():
        k, worst = int(np.count_nonzero(passes)), int(np.argmax(values))
        targets[name] = {"bound": float(bound), "passed": k, "count": samples, "pass_rate": k / samples,
                         "lower_bound": pass_rate_lower_bound(k, samples, confidence),
                         "worst": float(values[worst]), "worst_plant": dict(fresh[worst])}
    itae = np.where(ran, figures[:, :, ITAE].sum(axis=1), np.inf)
    return {"validation_seed": seed, "validation_samples": samples, "confidence": confidence, "pass_rate": pass_rate,
            "pass_rates": {name: t["pass_rate"] for name, t in targets.items()}, "targets": targets,
            "failed": [name for name, t in targets.items() if t["lower_bound"] < pass_rate],
            "plants": fresh, "itae_median": float(np.median(itae)), "itae_worst": float(np.max(itae))}
