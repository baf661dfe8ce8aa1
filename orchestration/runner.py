"""Run a scenario end to end: co-simulate every case, write CSVs, metrics, figures."""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from tcpa_fmi.orchestration.claims import ClaimResult, evaluate_claims
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.names import inside
from tcpa_fmi.orchestration.plots import plot_scenario
from tcpa_fmi.orchestration.results import case_metrics, metrics_entry, write_case_csv, write_json
from tcpa_fmi.orchestration.scenario import Case, Scenario

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ScenarioRun:
    """What a scenario run produced."""

    scenario: Scenario
    out_dir: Path | None
    """The scenario's results folder, None if nothing was written."""
    entries: list[dict[str, Any]]
    claims: list[ClaimResult]
    figures: list[Path]
    timings: dict[str, float] = field(default_factory=dict)
    """Wall time [s] per phase (``load FMUs``, ``simulate``, ``metrics``, ``write CSV``, ``figures``, ...)."""
    results: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    """Case name -> FMPy's structured result array, when asked for (``keep_results``)."""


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
    out_dir: Path | None,
    overrides: dict[str, Any] | None = None,
    presets: dict[str, str] | None = None,
    on_case: Callable[[Case], None] | None = None,
    figures: bool = True,
    loop: str = "native",
    cases: Sequence[str] | None = None,
    keep_results: bool = False,
) -> ScenarioRun:
    """Co-simulate every case of ``scenario`` and write ``out_dir/<id>/``.

    Parameters
    ----------
    scenario : Scenario
    fmu_dir : Path
        Folder of built FMUs.
    out_dir : Path or None
        Results root; the scenario writes ``<out_dir>/<id>/<case>.csv``,
        ``metrics.json`` and the figures.  None writes nothing.
    overrides, presets : dict, optional
        Passed to :class:`~tcpa_fmi.orchestration.master.Master`.
    on_case : callable, optional
        Called after each case (progress reporting).
    figures : bool
        Draw the figures.
    loop : {"native", "python"}
        The master's loop (see :class:`~tcpa_fmi.orchestration.master.Master`).
    cases : sequence of str, optional
        Names of the cases to run, in the scenario's order (default: every case).
    keep_results : bool
        Keep each case's result array in the run's ``results`` (default: only written).

    Raises
    ------
    ScenarioError
        If ``cases`` names a case the scenario does not have.

    The returned run's ``timings`` split its wall time into loading the FMUs,
    simulating, metrics and claims, writing the CSVs and drawing the figures.
    """
    target = None if out_dir is None else inside(out_dir, Path(out_dir) / scenario.id)
    cases = select_cases(scenario, cases)
    results = {}
    entries = []
    timings: dict[str, float] = {}
    with timed(timings, "load FMUs"):
        master = Master(scenario, fmu_dir, overrides, presets, loop=loop)
    with master:
        for case in cases:
            with timed(timings, "simulate"):
                result = master.run_case(case)
            if target is not None:
                with timed(timings, "write CSV"):
                    write_case_csv(inside(target, target / f"{case.name}.csv"), result)
            with timed(timings, "metrics"):
                entries.append(metrics_entry(case, case_metrics(scenario, result)))
            results[case.name] = result
            if on_case is not None:
                on_case(case)
    pngs = []
    if target is not None:
        with timed(timings, "write CSV"):
            write_json(target / "metrics.json", entries)
        with timed(timings, "figures"):
            pngs = plot_scenario(scenario, results, cases, target) if figures else []
    with timed(timings, "metrics"):
        claims = evaluate_claims(scenario, entries)
    return ScenarioRun(scenario, target, entries, claims, pngs, timings, results if keep_results else {})


def select_cases(scenario: Scenario, names: Sequence[str] | None) -> list[Case]:
    """The cases of ``scenario`` named in ``names`` (all if None), in the scenario's order.

    Raises
    ------
    ScenarioError
        If a name is not a case of the scenario.
    """
    cases = scenario.cases()
    if names is None:
        return cases
    known = [c.name for c in cases]
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ScenarioError(scenario.path, "cases", unknown, f"no such case (have: {', '.join(known)})")
    return [c for c in cases if c.name in set(names)]
