"""Run a scenario end to end: co-simulate every case, write CSVs, metrics, figures."""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from orchestration.claims import ClaimResult, evaluate_claims
from orchestration.master import Master
from orchestration.plots import plot_scenario
from orchestration.results import case_metrics, metrics_entry, write_case_csv, write_json
from orchestration.scenario import Case, Scenario

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ScenarioRun:
    """What a scenario run produced."""

    scenario: Scenario
    out_dir: Path
    entries: list[dict[str, Any]]
    claims: list[ClaimResult]
    figures: list[Path]
    timings: dict[str, float] = field(default_factory=dict)
    """Wall time [s] per phase (``load FMUs``, ``simulate``, ``metrics``, ``write CSV``, ``figures``, ...)."""


@contextmanager
def timed(timings: dict[str, float], phase: str) -> Iterator[None]:
    """Add the wall time of the block to ``timings[phase]`` [s]."""
    start = time.perf_counter()
    try:
        yield
    finally:
        timings[phase] = timings.get(phase, 0.0) + time.perf_counter() - start


def run_scenario(
    scenario: Scenario,
    fmu_dir: Path,
    out_dir: Path,
    overrides: dict[str, Any] | None = None,
    presets: dict[str, str] | None = None,
    on_case: Callable[[Case], None] | None = None,
    figures: bool = True,
    loop: str = "native",
) -> ScenarioRun:
    """Co-simulate every case of ``scenario`` and write ``out_dir/<id>/``.

    Parameters
    ----------
    scenario : Scenario
    fmu_dir : Path
        Folder of built FMUs.
    out_dir : Path
        Results root; the scenario writes ``<out_dir>/<id>/<case>.csv``,
        ``metrics.json`` and the figures.
    overrides, presets : dict, optional
        Passed to :class:`~orchestration.master.Master`.
    on_case : callable, optional
        Called after each case (progress reporting).
    figures : bool
        Draw the figures.
    loop : {"native", "python"}
        The master's loop (see :class:`~orchestration.master.Master`).

    The returned run's ``timings`` split its wall time into loading the FMUs,
    simulating, metrics and claims, writing the CSVs and drawing the figures.
    """
    target = Path(out_dir) / scenario.id
    cases = scenario.cases()
    results = {}
    entries = []
    timings: dict[str, float] = {}
    with timed(timings, "load FMUs"):
        master = Master(scenario, fmu_dir, overrides, presets, loop=loop)
    with master:
        for case in cases:
            with timed(timings, "simulate"):
                result = master.run_case(case)
            with timed(timings, "write CSV"):
                write_case_csv(target / f"{case.name}.csv", result)
            with timed(timings, "metrics"):
                entries.append(metrics_entry(case, case_metrics(scenario, result)))
            results[case.name] = result
            if on_case is not None:
                on_case(case)
    with timed(timings, "write CSV"):
        write_json(target / "metrics.json", entries)
    with timed(timings, "figures"):
        pngs = plot_scenario(scenario, results, cases, target) if figures else []
    with timed(timings, "metrics"):
        claims = evaluate_claims(scenario, entries)
    return ScenarioRun(scenario, target, entries, claims, pngs, timings)
