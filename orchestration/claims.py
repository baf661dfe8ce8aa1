"""Check a scenario's thesis claims against the metrics of its cases."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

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


def evaluate_claim(claim: Claim, entries: list[dict[str, Any]]) -> ClaimResult:
    """Evaluate one claim on metrics.json-style entries (see :func:`tcpa_fmi.orchestration.results.metrics_entry`)."""
    selected = [e for e in entries if _matches(e, claim.where)]
    value = lambda e: e["metrics"].get(claim.metric, math.nan)  # noqa: E731
    if not selected:
        return ClaimResult(claim, "no matching case", None)
    if claim.check in ("increasing", "decreasing"):
        if len(selected) < 2:
            return ClaimResult(claim, f"one matching case ({selected[0]['case']}): a trend needs two", None)
        values = [value(e) for e in selected]
        pairs = list(zip(values, values[1:]))
        # "grows with": never falls from one case to the next and ends higher than it starts
        # (an overshoot of 0 at the two smallest steps still grows with the amplitude)
        if claim.check == "increasing":
            ok = all(b >= a for a, b in pairs) and values[-1] > values[0]
        else:
            ok = all(b <= a for a, b in pairs) and values[-1] < values[0]
        ok = ok and not any(math.isnan(v) for v in values)
        measured = " -> ".join(_fmt(v) for v in values)
        return ClaimResult(claim, f"{measured} ({', '.join(_label(e, set(claim.where)) for e in selected)})", ok)
    if claim.check in ("below", "above"):
        values = [value(e) for e in selected]
        if claim.check == "below":
            ok = all(v < claim.bound for v in values)
        else:
            ok = all(v > claim.bound for v in values)
        shown = ", ".join(f"{_fmt(v)}" + (f" ({_label(e, set(claim.where))})" if len(selected) > 1 else "")
                          for v, e in zip(values, selected))
        return ClaimResult(claim, f"{shown} vs bound {claim.bound:g}", ok)
    # ratio checks: pair each selected case with the case equal to it on every other axis
    ratios = []
    for e in selected:
        target = {k: v for k, v in e.items() if k not in ("case", "metrics")}
        target.update(claim.versus)
        partner = [p for p in entries if _matches(p, target)]
        if len(partner) != 1:
            continue
        denominator = value(partner[0])
        ratios.append((value(e) / denominator if denominator else math.inf, e))
    if not ratios:
        return ClaimResult(claim, "no matching pair of cases", None)
    if claim.check == "ratio_below":
        ok = all(r < claim.bound for r, _ in ratios)
    else:
        ok = all(r > claim.bound for r, _ in ratios)
    skip = set(claim.where) | set(claim.versus)
    shown = ", ".join(f"{_fmt(r)}" + (f" ({_label(e, skip)})" if len(ratios) > 1 else "") for r, e in ratios)
    return ClaimResult(claim, f"ratio {shown} vs bound {claim.bound:g}", ok)


def evaluate_claims(scenario: Scenario, entries: list[dict[str, Any]]) -> list[ClaimResult]:
    """Evaluate every claim of a scenario."""
    return [evaluate_claim(claim, entries) for claim in scenario.claims]
