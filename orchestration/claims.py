"""Check a scenario's thesis claims against the metrics of its cases."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcpa_fmi.orchestration.scenario import Claim, Scenario


AGREES, DIFFERS, NOT_EVALUATED = "agrees", "differs", "not evaluated"
"""The three outcomes of a claim (:attr:`ClaimResult.status`)."""


@dataclass(frozen=True)
class ClaimResult:
    """A claim with what this run measured and whether it agrees.

    Attributes
    ----------
    claim : Claim
    measured : str
        What the run measured, as shown in the report (or why the claim was not evaluated).
    agrees : bool or None
        True if the measured values satisfy the claim, False if they do not, None if the claim was not
        evaluated: no case of the run (or no pair of cases, for a ratio) matches it, as when
        ``tcpa-fmi run --case`` runs a subset.
    """

    claim: Claim
    measured: str
    agrees: bool | None

    @property
    def status(self) -> str:
        """``"agrees"``, ``"differs"`` or ``"not evaluated"``."""
        return NOT_EVALUATED if self.agrees is None else AGREES if self.agrees else DIFFERS


def _matches(entry: dict[str, Any], where: dict[str, Any]) -> bool:
    return all(entry.get(axis) == value for axis, value in where.items())


def _fmt(value: float) -> str:
    return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.4g}"


def _label(entry: dict[str, Any], skip: set[str]) -> str:
    parts = [f"{k}={v}" for k, v in entry.items() if k not in ("case", "metrics") and k not in skip]
    return ", ".join(parts) or entry["case"]


def claim_cases(claim: Claim, entries: list[dict[str, Any]]) -> tuple[list[int], list[tuple[int, int]]]:
    """Which of ``entries`` a claim reads: the indices of those matching its ``where`` (in order) and, for a
    ratio check, the (case, partner) index pairs (the partner equal to the case on every axis but the
    claim's ``versus``, exactly one of them; a case without one is left out).

    Only an entry's ``case`` and labels are read, so the same cases with other metrics give the same indices.
    """
    selected = [i for i, e in enumerate(entries) if _matches(e, claim.where)]
    pairs = []
    if claim.check.startswith("ratio"):
        for i in selected:
            target = {k: v for k, v in entries[i].items() if k not in ("case", "metrics")}
            target.update(claim.versus)
            partner = [j for j, p in enumerate(entries) if _matches(p, target)]
            if len(partner) == 1:
                pairs.append((i, partner[0]))
    return selected, pairs


def ratios(numerator: np.ndarray, denominator: np.ndarray) -> np.ndarray:
    """A ratio claim's ratios: ``numerator / denominator``, and inf where the denominator is 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(denominator != 0, numerator / np.where(denominator != 0, denominator, 1.0), np.inf)


def claim_holds(claim: Claim, values: np.ndarray, selected: list[int], pairs: list[tuple[int, int]]) -> np.ndarray:
    """Whether a claim holds on each row of ``values``: (rows, entries) of the claim's metric, the entries
    as :func:`claim_cases` numbered them (``selected``, ``pairs`` its result; at least one selected, two for a
    trend, one pair for a ratio).  A NaN fails every check.

    - ``increasing`` / ``decreasing``: the selected values never fall (rise) from one to the next and end
      higher (lower) than they start;
    - ``below`` / ``above``: every selected value is below (above) the bound;
    - ``ratio_below`` / ``ratio_above``: every pair's :func:`ratios` is below (above) the bound.
    """
    values = np.asarray(values, dtype=float)
    if claim.check in ("increasing", "decreasing"):
        v = values[:, selected]
        step = np.diff(v, axis=1)
        if claim.check == "increasing":
            ok = np.all(step >= 0, axis=1) & (v[:, -1] > v[:, 0])
        else:
            ok = np.all(step <= 0, axis=1) & (v[:, -1] < v[:, 0])
        return ok & ~np.any(np.isnan(v), axis=1)
    if claim.check in ("below", "above"):
        v = values[:, selected]
    else:
        v = ratios(values[:, [i for i, _ in pairs]], values[:, [j for _, j in pairs]])
    return np.all(v < claim.bound, axis=1) if claim.check.endswith("below") else np.all(v > claim.bound, axis=1)


def evaluate_claim(claim: Claim, entries: list[dict[str, Any]]) -> ClaimResult:
    """Evaluate one claim on metrics.json-style entries (see :func:`tcpa_fmi.orchestration.results.metrics_entry`)."""
    selected, pairs = claim_cases(claim, entries)
    values = [e["metrics"].get(claim.metric, math.nan) for e in entries]
    if not selected:
        return ClaimResult(claim, "no matching case", None)
    if claim.check in ("increasing", "decreasing") and len(selected) < 2:
        return ClaimResult(claim, f"one matching case ({entries[selected[0]]['case']}): a trend needs two", None)
    if claim.check.startswith("ratio") and not pairs:
        return ClaimResult(claim, "no matching pair of cases", None)
    ok = bool(claim_holds(claim, np.array([values], dtype=float), selected, pairs)[0])
    if claim.check in ("increasing", "decreasing"):
        measured = " -> ".join(_fmt(values[i]) for i in selected)
        labels = ", ".join(_label(entries[i], set(claim.where)) for i in selected)
        return ClaimResult(claim, f"{measured} ({labels})", ok)
    if claim.check in ("below", "above"):
        shown = ", ".join(f"{_fmt(values[i])}" + (f" ({_label(entries[i], set(claim.where))})" if len(selected) > 1
                                                   else "") for i in selected)
        return ClaimResult(claim, f"{shown} vs bound {claim.bound:g}", ok)
    found = ratios(np.array([values[i] for i, _ in pairs]), np.array([values[j] for _, j in pairs]))
    skip = set(claim.where) | set(claim.versus)
    shown = ", ".join(f"{_fmt(float(r))}" + (f" ({_label(entries[i], skip)})" if len(pairs) > 1 else "")
                      for r, (i, _) in zip(found, pairs))
    return ClaimResult(claim, f"ratio {shown} vs bound {claim.bound:g}", ok)


def evaluate_claims(scenario: Scenario, entries: list[dict[str, Any]]) -> list[ClaimResult]:
    """Evaluate every claim of a scenario."""
    return [evaluate_claim(claim, entries) for claim in scenario.claims]
