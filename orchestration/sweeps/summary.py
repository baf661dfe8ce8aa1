"""A completed sweep's tables: ``samples.csv``, ``summary.json`` and ``summary.md``.

Rows are those of :func:`tcpa_fmi.orchestration.sweeps.execution.result_row`, one per
sample and case, read part by part from the sweep's Parquet files
(:mod:`tcpa_fmi.orchestration.sweeps.store`): the summary holds counts and the
columns it takes quantiles of, never every row.  Statistics of a metric use the
successful runs with a finite value (``n`` says how many), exactly (NumPy's
linear percentiles over every value); a thesis claim is evaluated per sample on that
sample's cases, exactly as ``tcpa-fmi run`` evaluates it on a run, and its
fraction is over the samples whose cases it needs all ran.  A claim bounding
every case it names (``below``, ``above``) is evaluated on those of its cases
the sweep runs (``note`` says so); a trend or ratio claim needs all of them.
Its pass rate carries the two-sided 95 % Clopper-Pearson interval of a binomial
proportion (``ci95``: SciPy's ``binomtest(holds, evaluated).proportion_ci(method="exact")``).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from tcpa_fmi.orchestration.claims import claim_cases, claim_holds
from tcpa_fmi.orchestration.results import atomic_path
from tcpa_fmi.orchestration.scenario import Case, Claim, Scenario
from tcpa_fmi.orchestration.sweeps.sampling import Vary
from tcpa_fmi.orchestration.sweeps.store import Layout, SampleColumns, _cell, table_rows

STATISTICS = ("mean", "std", "min", "p5", "p50", "p95", "max")


def statistics(values) -> dict[str, Any]:
    """n and mean, std (sample, ddof = 1), min, p5, p50, p95, max of the finite ``values`` (None if none)."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return {"n": 0, **{k: None for k in STATISTICS}}
    p5, p50, p95 = np.percentile(x, [5, 50, 95])
    return {"n": int(x.size), "mean": float(x.mean()), "std": float(x.std(ddof=1)) if x.size > 1 else 0.0,
            "min": float(x.min()), "p5": float(p5), "p50": float(p50), "p95": float(p95), "max": float(x.max())}


def needed_cases(claim: Claim, cases: list[Case]) -> list[str]:
    """Names of the cases of ``cases`` a claim reads (its ``where`` cases and, for ratios, their partners)."""
    def matches(case: Case, where: dict[str, Any]) -> bool:
        return all(case.labels.get(axis) == value for axis, value in where.items())

    selected = [c for c in cases if matches(c, claim.where)]
    names = [c.name for c in selected]
    if claim.check.startswith("ratio"):
        for c in selected:
            names += [p.name for p in cases if p.labels == {**c.labels, **claim.versus} and p.name not in names]
    return names


def claim_fractions(scenario: Scenario, cases: list[Case], metric: Callable[[str], np.ndarray],
                    failed: np.ndarray) -> list[dict[str, Any]]:
    """Per thesis claim: in how many samples it still holds, of how many it could be evaluated on.

    Parameters
    ----------
    scenario : Scenario
    cases : list of Case
        The sweep's cases, in order.
    metric : callable
        ``metric(name)``: the metric ``name`` of every sample (rows) in every case (columns, in ``cases``
        order), NaN where a run has none.
    failed : numpy.ndarray
        bool, (samples, cases): the runs that failed.
    """
    swept = [c.name for c in cases]
    out = []
    for claim in scenario.claims:
        entry = {"thesis": claim.thesis, "metric": claim.metric, "check": claim.check, "where": claim.where,
                 "holds": 0, "evaluated": 0, "fraction": None}
        named = needed_cases(claim, scenario.cases())
        needed = [n for n in named if n in swept]
        partial = claim.check in ("below", "above")  # an every-case bound also holds or not on a subset
        if not needed or (len(needed) < len(named) and not partial):
            missing = [n for n in named if n not in swept]
            shown = ", ".join(missing[:3]) + (", ..." if len(missing) > 3 else "")
            entry["note"] = (f"not evaluated: needs {len(missing)} case(s) not in the sweep ({shown})" if missing
                             else "not evaluated: no case matches")
            out.append(entry)
            continue
        if len(needed) < len(named):
            entry["note"] = f"on the {len(needed)} of its {len(named)} cases in the sweep"
        labels = {c.name: c.labels for c in cases}
        selected, pairs = claim_cases(claim, [{"case": n, **labels[n]} for n in needed])
        trend = claim.check in ("increasing", "decreasing")
        # what evaluate_claim leaves not evaluated (no pair of the cases matches a ratio, a trend of one case)
        if selected and not (trend and len(selected) < 2) and not (claim.check.startswith("ratio") and not pairs):
            columns = [swept.index(n) for n in needed]
            ran = ~np.any(failed[:, columns], axis=1)
            holds = claim_holds(claim, metric(claim.metric)[np.ix_(ran, columns)], selected, pairs)
            entry["evaluated"], entry["holds"] = int(ran.sum()), int(holds.sum())
        if entry["evaluated"]:
            entry["fraction"] = entry["holds"] / entry["evaluated"]
        out.append(entry)
    return out


def _by_sample(samples: np.ndarray, case_index: np.ndarray, values: np.ndarray, cases: int,
               fill: Any) -> np.ndarray:
    """``values`` of runs (run ``k`` is sample ``samples[k]`` in case number ``case_index[k]``) as (samples,
    cases), the samples in ascending order; ``fill`` where a sample has no run of a case."""
    ids, rows = np.unique(samples, return_inverse=True)
    out = np.full((len(ids), cases), fill, dtype=np.asarray(values).dtype)
    out[rows, case_index] = values
    return out


def clopper_pearson(holds: int, evaluated: int) -> list[float]:
    """Two-sided 95 % Clopper-Pearson interval [low, high] of the pass rate ``holds / evaluated``."""
    # imported here: scipy.stats takes longer to import than the rest of a worker's modules, which import this
    # package to run batches and never compute an interval
    from scipy.stats import binomtest

    ci = binomtest(holds, evaluated).proportion_ci(confidence_level=0.95, method="exact")
    return [float(ci.low), float(ci.high)]


class ClaimCounts:
    """Per thesis claim, holds and evaluated summed over parts of the sweep (each holds whole samples)."""

    def __init__(self, scenario: Scenario, cases: list[Case]):
        self.scenario, self.cases = scenario, cases
        self.entries: list[dict[str, Any]] | None = None

    def add(self, rows: list[dict[str, Any]]) -> None:
        """Count the claims on ``rows`` (:func:`~tcpa_fmi.orchestration.sweeps.execution.result_row`, whole
        samples)."""
        index = {c.name: i for i, c in enumerate(self.cases)}
        samples = np.array([r["sample"] for r in rows], dtype=np.int64)
        case_index = np.array([index[r["case"]] for r in rows], dtype=np.int64)
        failed = _by_sample(samples, case_index, np.array([bool(r["error"]) for r in rows], dtype=bool),
                            len(self.cases), True)

        def metric(name: str) -> np.ndarray:
            values = np.array([r["metrics"].get(name, math.nan) for r in rows], dtype=float)
            return _by_sample(samples, case_index, values, len(self.cases), math.nan)

        self._add(claim_fractions(self.scenario, self.cases, metric, failed))

    def add_table(self, table: pa.Table) -> None:
        """Count the claims on a part of the sweep (a table of :class:`~tcpa_fmi.orchestration.sweeps.store.Layout`,
        whole samples)."""
        index = {c.name: i for i, c in enumerate(self.cases)}
        samples = table.column("sample").to_numpy()
        names = table.column("case").to_pylist()
        case_index = np.array([index[n] for n in names], dtype=np.int64)
        errors = pc.not_equal(table.column("error"), "").to_numpy(zero_copy_only=False)
        failed = _by_sample(samples, case_index, errors, len(self.cases), True)

        def metric(name: str) -> np.ndarray:
            values = (table.column(name).to_numpy(zero_copy_only=False).astype(float)
                      if name in table.column_names else np.full(table.num_rows, math.nan))
            return _by_sample(samples, case_index, values, len(self.cases), math.nan)

        self._add(claim_fractions(self.scenario, self.cases, metric, failed))

    def _add(self, part: list[dict[str, Any]]) -> None:
        if self.entries is None:
            self.entries = part
            return
        for total, entry in zip(self.entries, part):
            total["holds"] += entry["holds"]
            total["evaluated"] += entry["evaluated"]

    def result(self) -> list[dict[str, Any]]:
        entries = self.entries if self.entries is not None else claim_fractions(
            self.scenario, self.cases, lambda name: np.empty((0, len(self.cases))),
            np.zeros((0, len(self.cases)), dtype=bool))
        for entry in entries:
            entry["fraction"] = entry["holds"] / entry["evaluated"] if entry["evaluated"] else None
            entry["ci95"] = clopper_pearson(entry["holds"], entry["evaluated"]) if entry["evaluated"] else None
        return entries


def summarize_parts(scenario: Scenario, cases: list[Case], varies: tuple[Vary, ...], config: dict[str, Any],
                    tables: Iterator[pa.Table], samples: Path) -> dict[str, Any]:
    """The contents of ``summary.json`` of a completed sweep: its counts and claims from ``tables`` (the
    sweep's parts in order, read one at a time), its statistics from the columns of ``samples.parquet``."""
    layout = Layout.of(scenario, cases, varies)
    claims = ClaimCounts(scenario, cases)
    runs = failed_runs = failed_samples = 0
    failures: list[dict[str, Any]] = []
    for table in tables:
        runs += table.num_rows
        errors = pc.not_equal(table.column("error"), "")
        bad = int(pc.sum(errors).as_py() or 0)
        if bad:
            failed_runs += bad
            failed_samples += len(pc.unique(pc.filter(table.column("sample"), errors)))
        if bad and len(failures) < 20:
            failures += [{"sample": r["sample"], "case": r["case"], "values": r["values"], "error": r["error"]}
                         for r in table_rows(pc.filter(table, errors), layout)][:20 - len(failures)]
        if scenario.claims:
            claims.add_table(table)
    columns = SampleColumns(samples, [c.name for c in cases])
    masks = {case.name: columns.succeeded(case.name) for case in cases}
    metrics: dict[str, dict[str, Any]] = {case.name: {} for case in cases}
    for name in layout.metrics:  # one column in memory at a time
        values = columns.column(name)
        for case in cases:
            metrics[case.name][name] = statistics(values[masks[case.name]])
    return {
        "scenario": scenario.id,
        "samples": config["samples"],
        "seed": config["seed"],
        "vary": [v.text for v in varies],
        "cases": [c.name for c in cases],
        "runs": runs,
        "failed_runs": failed_runs,
        "failed_samples": failed_samples,
        "metrics": metrics,
        "claims": claims.result(),
        "failures": failures,
    }


def summarize(scenario: Scenario, cases: list[Case], varies: tuple[Vary, ...], config: dict[str, Any],
              rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The contents of ``summary.json`` from rows in memory (what :func:`summarize_parts` gives from files)."""
    failed = [r for r in rows if r["error"]]
    metrics = {}
    for case in cases:
        ok = [r for r in rows if r["case"] == case.name and not r["error"]]
        metrics[case.name] = {m.name: statistics([r["metrics"][m.name] for r in ok]) for m in scenario.metrics}
    counts = ClaimCounts(scenario, cases)
    counts.add(rows)
    return {
        "scenario": scenario.id,
        "samples": config["samples"],
        "seed": config["seed"],
        "vary": [v.text for v in varies],
        "cases": [c.name for c in cases],
        "runs": len(rows),
        "failed_runs": len(failed),
        "failed_samples": len({r["sample"] for r in failed}),
        "metrics": metrics,
        "claims": counts.result(),
        "failures": [{"sample": r["sample"], "case": r["case"], "values": r["values"], "error": r["error"]}
                     for r in failed[:20]],
    }


def write_samples_csv(path: Path, scenario: Scenario, varies: tuple[Vary, ...], rows: list[dict[str, Any]]) -> None:
    """``samples.csv``: sample, seed, case, the case's axis labels, every sampled value, every metric, error.

    Values carry 17 significant digits (Python's repr); a missing or non-finite value is an empty cell;
    an error message is written on one line.
    """
    axes = list(scenario.axes)
    targets = [v.target for v in varies]
    names = [m.name for m in scenario.metrics]
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["sample", "seed", "case", *axes, *targets, *names, "error"])
        for r in rows:
            writer.writerow([r["sample"], r["seed"], r["case"], *(_cell(r["labels"].get(a, "")) for a in axes),
                             *(_cell(r["values"][t]) for t in targets),
                             *(_cell(r["metrics"].get(n, math.nan)) for n in names), " ".join(r["error"].split())])


def write_samples_csv_from_parquet(path: Path, samples: Path, layout: Layout) -> None:
    """``samples.csv`` of ``samples.parquet``, the same bytes :func:`write_samples_csv` writes of its rows
    (read a row group at a time)."""
    names = [*layout.axes, *layout.targets, *layout.metrics]
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["sample", "seed", "case", *names, "error"])
        for batch in pq.ParquetFile(samples).iter_batches(batch_size=ROWS_AT_ONCE):
            data = batch.to_pydict()
            for i in range(batch.num_rows):
                writer.writerow([data["sample"][i], data["seed"][i], data["case"][i],
                                 *("" if data[n][i] is None else _cell(data[n][i]) for n in names),
                                 " ".join(data["error"][i].split())])


ROWS_AT_ONCE = 8192
"""Rows of ``samples.parquet`` read at a time to write ``samples.csv``."""


def _number(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.4g}"


def summary_markdown(summary: dict[str, Any], scenario: Scenario, figures: list[Path]) -> str:
    """``summary.md``: what was varied, median [p5, p95] of each metric per case, claims, failures, figures."""
    names = [m.name for m in scenario.metrics]
    lines = [f"# Robustness sweep of {scenario.id}", "",
             f"{summary['samples']} samples (seed {summary['seed']}) of "
             + ", ".join(f"`{v}`" for v in summary["vary"])
             + f"; {len(summary['cases'])} case(s) each, {summary['runs']} runs, "
             f"{summary['failed_runs']} failed (in {summary['failed_samples']} samples).", "",
             "## Metrics: median [5th, 95th percentile]", "",
             "| case | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for case, stats in summary["metrics"].items():
        cells = [f"{_number(s['p50'])} [{_number(s['p5'])}, {_number(s['p95'])}]" for s in stats.values()]
        lines.append(f"| {case} | " + " | ".join(cells) + " |")
    lines += ["", "## Thesis claims: samples in which each still holds", "", "| claim | holds |", "|---|---|"]
    for c in summary["claims"]:
        if c["fraction"] is None:
            held = c.get("note", "not evaluated: every sample failed in a case it needs")
        else:
            low, high = c["ci95"]
            held = (f"{c['holds']} of {c['evaluated']} ({100 * c['fraction']:.1f} %; 95 % Clopper-Pearson "
                    f"{100 * low:.1f}-{100 * high:.1f} %)")
            held += f", {c['note']}" if "note" in c else ""
        thesis = c["thesis"].replace("|", "\\|")  # "|r - y|" would end the table cell
        lines.append(f"| {thesis} | {held} |")
    if summary["failures"]:
        lines += ["", "## Failed runs (first few)", ""]
        lines += [f"- sample {f['sample']}, {f['case']}: {f['error']}" for f in summary["failures"][:5]]
    if figures:
        lines += ["", "## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figures]
    return "\n".join(lines) + "\n"
