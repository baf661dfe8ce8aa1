"""The reproduction report: each scenario's figures and claim table beside the thesis."""

from __future__ import annotations

import math
from pathlib import Path

from tcpa_fmi.orchestration.claims import AGREES, DIFFERS, NOT_EVALUATED
from tcpa_fmi.orchestration.results import atomic_path
from tcpa_fmi.orchestration.runner import ScenarioRun


MARKS = {AGREES: "yes", DIFFERS: "**no**", NOT_EVALUATED: "not evaluated"}
"""The report's "agrees?" column per :attr:`~tcpa_fmi.orchestration.claims.ClaimResult.status`."""


def _fmt(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def render_report(runs: list[ScenarioRun], out_dir: Path) -> str:
    """Markdown text of the report for ``runs`` whose results lie under ``out_dir``."""
    statuses = [c.status for run in runs for c in run.claims]
    skipped = statuses.count(NOT_EVALUATED)
    lines = [
        "# tcpa-fmi reproduction report",
        "",
        f"{len(runs)} scenario(s), {statuses.count(AGREES)} of {len(statuses)} thesis claims reproduced"
        + (f" ({skipped} not evaluated: no case of the run matches them)." if skipped else "."),
        "Every run co-simulates the FMUs of `fmus/build/` with FMPy at the scenario's step (1 ms).",
        "",
    ]
    for run in runs:
        s = run.scenario
        lines += [f"## {s.id}: {s.title}", "", f"Thesis: {s.thesis}", ""]
        if s.notes.strip():
            lines += [s.notes.strip(), ""]
        lines += ["| metric | thesis claim | this run | agrees? |", "|---|---|---|---|"]
        for c in run.claims:
            lines.append(f"| {c.claim.metric} | {c.claim.thesis} | {c.measured} | {MARKS[c.status]} |")
        lines.append("")
        names = _metric_names(run)
        if names:
            lines += ["| case | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
            for entry in (e for e in run.entries if e["metrics"]):
                lines.append(f"| {entry['case']} | " + " | ".join(_fmt(entry["metrics"].get(m)) for m in names) + " |")
            lines.append("")
        for png in run.figures:
            rel = png.relative_to(out_dir)
            lines += [f"![{s.id} {png.stem}]({rel.as_posix()})", ""]
    return "\n".join(lines) + "\n"


def _metric_names(run: ScenarioRun) -> list[str]:
    """The per-case metrics of the run's entries, in first-seen order.

    Taken from the entries rather than ``scenario.metrics``: an FRA scenario has no
    ``[metrics]`` table, its entries carry one row per (amplitude, offset) condition.
    """
    names: dict[str, None] = {}
    for entry in run.entries:
        names.update(dict.fromkeys(entry["metrics"]))
    return list(names)


def write_report(runs: list[ScenarioRun], out_dir: Path) -> Path:
    """Write ``out_dir/report.md`` atomically and return its path."""
    path = Path(out_dir) / "report.md"
    text = render_report(runs, Path(out_dir))
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path
