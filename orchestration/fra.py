"""Frequency response analysis scenarios (``[fra]`` table): parallel sine runs, Bode plots, claims.

Each (condition, frequency) pair is one co-simulation of the scenario's FMUs
with the Reference set to v = A sin(2 pi f t) + V_off, long enough for the
settling and measured periods of :func:`tcpa_fmi.identification.fra.periods_for`.
The pairs run in worker processes (``spawn``: each worker imports the package,
loads its own FMU instances once, and its BLAS gets its share of the cores)
over all cores, longest first, each with the master's native loop unless
``loop="python"`` (the library is built in the parent first, so the workers
only load it). ``tcpa-fmi reproduce`` runs the pairs in its one pool of
every scenario instead (:mod:`tcpa_fmi.orchestration.scenario_pool`,
:func:`run_point_in_worker`, :func:`finish_fra_scenario`).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Callable
import multiprocessing

import numpy as np

from tcpa_fmi.orchestration.claims import ClaimResult
from tcpa_fmi.orchestration.results import atomic_path, write_json
from tcpa_fmi.orchestration.scenario import Case, Claim, Scenario, load_scenario
from tcpa_fmi.orchestration.worker_threads import share_cores
from tcpa_fmi.identification.fra import analyse, periods_for


@dataclass(frozen=True)
class FraPoint:
    """One analysed frequency of one condition."""

    amplitude: float
    offset: float
    frequency: float
    gain_db: float
    phase_deg: float
    coherence: float

    @property
    def normalised_gain_db(self) -> float:
        """Gain divided by 2 V_off [dB] (thesis Fig. 11)."""
        return self.gain_db - 20 * math.log10(2 * self.offset)


_WORKER: dict = {}


def _pool_worker_init(workers: int, scenario_path: str, fmu_dir: str, loop: str) -> None:
    """A worker of :func:`run_fra`'s pool of ``workers``: its share of the cores, then the FMUs."""
    share_cores(workers)
    _worker_init(scenario_path, fmu_dir, loop)


def _worker_init(scenario_path: str, fmu_dir: str, loop: str) -> None:
    """Load the scenario and its FMUs in this worker process, once; they are freed when it exits."""
    from multiprocessing.util import Finalize

    from tcpa_fmi.orchestration.master import Master

    if _WORKER.get("key") == (scenario_path, fmu_dir, loop):
        return
    if "master" in _WORKER:
        _WORKER.pop("finalize")()  # another scenario's FMUs
    scenario = load_scenario(Path(scenario_path))
    master = Master(scenario, Path(fmu_dir), loop=loop)
    _WORKER.update(key=(scenario_path, fmu_dir, loop), scenario=scenario, master=master,
                   finalize=Finalize(master, master.close, exitpriority=10))


def _duration(scenario: Scenario, f: float) -> tuple[int, int, float]:
    settle, measure = periods_for(f, time_constant=scenario.fra.time_constant)
    h = scenario.step_size
    return settle, measure, math.ceil((settle + measure) / f / h) * h


def _run_point(amplitude: float, offset: float, f: float) -> FraPoint:
    scenario: Scenario = _WORKER["scenario"]
    master = _WORKER["master"]
    spec = scenario.fra
    settle, measure, duration = _duration(scenario, f)
    settings = {f"{spec.input}.amplitude": amplitude, f"{spec.input}.offset": offset,
                f"{spec.input}.frequency": f}
    time, signals = master.run_arrays(Case(f"A{amplitude:g}_Voff{offset:g}_f{f:.4g}", {}, settings), duration)
    point = analyse(time, signals[f"{spec.input}.r"], signals[spec.output], f, amplitude, offset, settle, measure)
    return FraPoint(amplitude, offset, f, point.gain_db, point.phase_deg, point.coherence)


def fra_tasks(scenario: Scenario) -> list[tuple[float, float, float]]:
    """The (amplitude [V], offset [V], frequency [Hz]) of every run of ``scenario.fra``, longest run first."""
    spec = scenario.fra
    tasks = [(a, v, f) for a, v in spec.conditions for f in spec.frequencies]
    return sorted(tasks, key=lambda task: -_duration(scenario, task[2])[2])


def fra_task_steps(scenario: Scenario, frequency: float) -> int:
    """Co-simulation steps of the run at ``frequency`` [Hz]."""
    return int(round(_duration(scenario, frequency)[2] / scenario.step_size))


def run_point_in_worker(scenario_path: str, fmu_dir: str, loop: str, amplitude: float, offset: float,
                        f: float) -> tuple[FraPoint, float]:
    """Run and analyse one point in any worker process (its FMUs loaded on its first point); return it and its wall time [s]."""
    import time

    start = time.perf_counter()
    _worker_init(scenario_path, fmu_dir, loop)
    point = _run_point(amplitude, offset, f)
    return point, time.perf_counter() - start


def run_fra(scenario: Scenario, fmu_dir: Path, workers: int | None = None,
            on_point: Callable[[FraPoint], None] | None = None, loop: str = "native") -> list[FraPoint]:
    """Run every (condition, frequency) of ``scenario.fra`` in parallel; return the points sorted.

    ``loop`` is the master's loop in the workers (see :class:`~tcpa_fmi.orchestration.master.Master`).
    """
    if loop == "native":
        from tcpa_fmi.orchestration.native_loop import build_library

        build_library()
    tasks = fra_tasks(scenario)
    workers = workers or os.cpu_count() or 1
    context = multiprocessing.get_context("spawn")
    points = []
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_pool_worker_init,
                             initargs=(workers, str(scenario.path), str(fmu_dir), loop)) as pool:
        futures = [pool.submit(_run_point, *task) for task in tasks]
        for future in as_completed(futures):
            point = future.result()
            points.append(point)
            if on_point is not None:
                on_point(point)
    return sorted(points, key=lambda p: (p.amplitude, p.offset, p.frequency))


def _series(points: list[FraPoint], amplitude: float | None = None, offset: float | None = None):
    chosen = [p for p in points if (amplitude is None or p.amplitude == amplitude)
              and (offset is None or p.offset == offset)]
    groups: dict[tuple[float, float], list[FraPoint]] = {}
    for p in chosen:
        groups.setdefault((p.amplitude, p.offset), []).append(p)
    return groups


def fra_claims(points: list[FraPoint]) -> list[ClaimResult]:
    """The thesis's statements on the frequency response, checked on the points."""
    results = []
    by_offset = _series(points, amplitude=1.0)
    offsets = sorted(v for _, v in by_offset)
    f_ref = sorted({p.frequency for p in points})[len({p.frequency for p in points}) // 2]
    gains = [next(p.gain_db for p in by_offset[(1.0, v)] if p.frequency == f_ref) for v in offsets]
    results.append(ClaimResult(
        Claim(f"The gain grows with the offset voltage V_off (Fig. 9), at f = {f_ref:.3g} Hz", "gain_db", "increasing"),
        " -> ".join(f"{g:.2f} dB" for g in gains) + f" (V_off = {', '.join(f'{v:g}' for v in offsets)} V)",
        all(b > a for a, b in zip(gains, gains[1:]))))
    # Above the thermal corner (0.022 Hz) the bench is close to linear in u = v^2 and the normalised
    # curves overlap; towards DC its natural convection, which grows with the temperature rise,
    # lowers the static gain at high V_off, so the spread there is reported, not claimed.
    spread, spread_low = 0.0, 0.0
    for f in sorted({p.frequency for p in points}):
        values = [p.normalised_gain_db for p in points if p.frequency == f]
        if f >= 0.03:
            spread = max(spread, max(values) - min(values))
        else:
            spread_low = max(spread_low, max(values) - min(values))
    results.append(ClaimResult(
        Claim("Divided by 2 V_off, the gain curves of every condition overlap (Fig. 11): spread below 0.5 dB "
              "above the thermal corner (f >= 0.03 Hz)", "normalised_spread_db", "below", bound=0.5),
        f"{spread:.3f} dB vs bound 0.5 (below 0.03 Hz: {spread_low:.3f} dB, the bench's convection nonlinearity)",
        spread < 0.5))
    weak = [p for p in points if p.amplitude <= p.offset / 2]
    low = min(p.coherence for p in weak)
    results.append(ClaimResult(
        Claim("Coherence >= 0.99 where A <= V_off / 2 (linear range of the analyser)", "coherence", "above", bound=0.99),
        f"min {low:.4f} over {len(weak)} points vs bound 0.99", low >= 0.99))
    reference = sorted(_series(points, amplitude=1.0, offset=2.0)[(1.0, 2.0)], key=lambda p: p.frequency)
    high = [p for p in reference if p.frequency >= 0.25]
    slope = np.polyfit(np.log10([p.frequency for p in high]), [p.gain_db for p in high], 1)[0]
    results.append(ClaimResult(
        Claim("Above the thermal corner the gain falls at -20 dB/decade (first-order thermal dynamics, Fig. 9)",
              "slope_db_per_decade", "below", bound=-18.0),
        f"{slope:.2f} dB/dec over 0.25-1 Hz (A = 1 V, V_off = 2 V), expected -20 +/- 2", -22.0 < slope < -18.0))
    return results


def plot_fra(scenario: Scenario, points: list[FraPoint], out_dir: Path) -> list[Path]:
    """Bode plots per condition set and the normalised overlap plot; return the PNG paths."""
    from tcpa_fmi.orchestration.plot_canvas import TextCache, best_legend, new_figure
    from tcpa_fmi.orchestration.plots import DPI, save_png

    written = []
    text = TextCache()  # the three figures share their tick labels and legend entries
    sets = {
        "bode_amplitude": ("(a) V_off = 2 V, A varied", _series(points, offset=2.0), False),
        "bode_offset": ("(b) A = 1 V, V_off varied", _series(points, amplitude=1.0), False),
        "normalised": ("gain / (2 V_off), every condition", _series(points), True),
    }
    for name, (title, groups, normalised) in sets.items():
        fig, axes = new_figure(3 if not normalised else 1, (7, 7 if not normalised else 3.5), DPI, text)
        for (a, v), series in sorted(groups.items()):
            series = sorted(series, key=lambda p: p.frequency)
            f = [p.frequency for p in series]
            label = f"A = {a:g} V, V_off = {v:g} V"
            if normalised:
                axes[0, 0].semilogx(f, [p.normalised_gain_db for p in series], marker=".", label=label)
                axes[0, 0].set_ylabel("gain / (2 V_off) [dB]")
            else:
                axes[0, 0].semilogx(f, [p.gain_db for p in series], marker=".", label=label)
                axes[1, 0].semilogx(f, [p.phase_deg for p in series], marker=".")
                axes[2, 0].semilogx(f, [p.coherence for p in series], marker=".")
                axes[0, 0].set_ylabel("gain [dB]")
                axes[1, 0].set_ylabel("phase [deg]")
                axes[2, 0].set_ylabel("coherence")
        for ax in axes[:, 0]:
            ax.grid(True, which="both", alpha=0.3)
        best_legend(axes[0, 0], fontsize=7)
        axes[-1, 0].set_xlabel("frequency [Hz]")
        fig.suptitle(f"{scenario.id}: {title}", fontsize=10)
        written.append(save_png(fig, out_dir / f"{name}.png"))
    return written


def write_fra_csv(path: Path, points: list[FraPoint]) -> None:
    """One row per point: amplitude, offset, frequency, gain, phase, coherence, normalised gain."""
    header = "amplitude_V,offset_V,frequency_Hz,gain_dB,phase_deg,coherence,normalised_gain_dB"
    rows = [[p.amplitude, p.offset, p.frequency, p.gain_db, p.phase_deg, p.coherence, p.normalised_gain_db]
            for p in points]
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.array(rows), fmt="%.10g", delimiter=",", header=header, comments="")


def fra_entries(points: list[FraPoint]) -> list[dict]:
    """metrics.json entries: one per condition with its worst coherence and gain range."""
    entries = []
    for (a, v), series in sorted(_series(points).items()):
        entries.append({"case": f"A-{a:g}_Voff-{v:g}", "amplitude": a, "offset": v, "metrics": {
            "min_coherence": min(p.coherence for p in series),
            "gain_db_min_f": min(series, key=lambda p: p.frequency).gain_db,
            "gain_db_max_f": max(series, key=lambda p: p.frequency).gain_db,
        }})
    return entries


def run_fra_scenario(scenario: Scenario, fmu_dir: Path, out_dir: Path, workers: int | None = None,
                     on_point: Callable[[FraPoint], None] | None = None, loop: str = "native"):
    """Run, write ``fra.csv``, ``metrics.json`` and the plots; return a ScenarioRun.

    Its ``timings``: ``simulate`` is the wall time of the worker pool (starting
    the workers and loading their FMUs included), ``metrics`` the analysis
    summary and claims, ``write CSV`` and ``figures`` as in
    :func:`~tcpa_fmi.orchestration.runner.run_scenario`.
    """
    from tcpa_fmi.orchestration.runner import timed

    timings: dict[str, float] = {}
    with timed(timings, "simulate"):
        points = run_fra(scenario, fmu_dir, workers, on_point, loop)
    return finish_fra_scenario(scenario, points, out_dir, timings)


def finish_fra_scenario(scenario: Scenario, points: list[FraPoint], out_dir: Path, timings: dict[str, float]):
    """Write ``fra.csv``, ``metrics.json`` and the plots of ``points``, evaluate the claims; return a ScenarioRun.

    ``timings`` (``simulate`` of the points) gets the phases of this work added, as in
    :func:`run_fra_scenario`.
    """
    from tcpa_fmi.orchestration.runner import ScenarioRun, timed

    points = sorted(points, key=lambda p: (p.amplitude, p.offset, p.frequency))
    target = Path(out_dir) / scenario.id
    timings = dict(timings)
    with timed(timings, "write CSV"):
        write_fra_csv(target / "fra.csv", points)
    with timed(timings, "metrics"):
        entries = fra_entries(points)
        claims = fra_claims(points)
    with timed(timings, "write CSV"):
        write_json(target / "metrics.json", entries)
    with timed(timings, "figures"):
        figures = plot_fra(scenario, points, target)
    return ScenarioRun(scenario, target, entries, claims, figures, timings)
