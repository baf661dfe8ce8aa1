"""Run a scenario end to end: co-simulate every case, write CSVs, metrics, figures."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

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


def run_scenario(
    scenario: Scenario,
    fmu_dir: Path,
    out_dir: Path,
    overrides: dict[str, Any] | None = None,
    presets: dict[str, str] | None = None,
    on_case: Callable[[Case], None] | None = None,
    figures: bool = True,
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
    """
    target = Path(out_dir) / scenario.id
    cases = scenario.cases()
    results = {}
    entries = []
    with Master(scenario, fmu_dir, overrides, presets) as master:
        for case in cases:
            result = master.run_case(case)
            write_case_csv(target / f"{case.name}.csv", result)
            entries.append(metrics_entry(case, case_metrics(scenario, result)))
            results[case.name] = result
            if on_case is not None:
                on_case(case)
    write_json(target / "metrics.json", entries)
    pngs = plot_scenario(scenario, results, cases, target) if figures else []
    return ScenarioRun(scenario, target, entries, evaluate_claims(scenario, entries), pngs)
