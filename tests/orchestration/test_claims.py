"""A thesis claim agrees, differs, or is not evaluated (no case of the run matches it): orchestration/claims.py."""

from __future__ import annotations

import pytest

import tcpa_fmi
from tcpa_fmi.orchestration.claims import ClaimResult, evaluate_claim, evaluate_claims
from tcpa_fmi.orchestration.report import render_report
from tcpa_fmi.orchestration.runner import ScenarioRun
from tcpa_fmi.orchestration.scenario import Claim, load_scenario


def entry(controller: str, amplitude: int, overshoot: float) -> dict:
    return {"case": f"controller-{controller}_amplitude-{amplitude}", "controller": controller,
            "amplitude": amplitude, "metrics": {"overshoot_pct": overshoot}}


ENTRIES = [entry("PI", 1, 0.0), entry("PI", 2, 3.0), entry("PI", 3, 7.0), entry("PI-AW", 1, 0.1),
           entry("PI-AW", 2, 0.2), entry("PI-AW", 3, 0.3)]
GROWS = Claim("PI overshoot grows with the amplitude", "overshoot_pct", "increasing", {"controller": "PI"})
FALLS = Claim("PI-AW overshoot falls with the amplitude", "overshoot_pct", "decreasing", {"controller": "PI-AW"})
BELOW = Claim("PI-AW overshoot below 0.25 %", "overshoot_pct", "below", {"controller": "PI-AW"}, bound=0.25)
RATIO = Claim("PI overshoots 10x PI-AW", "overshoot_pct", "ratio_above", {"controller": "PI"},
              {"controller": "PI-AW"}, 10.0)


@pytest.mark.parametrize("claim, agrees, status, measured", [
    (GROWS, True, "agrees", "0 -> 3 -> 7 (amplitude=1, amplitude=2, amplitude=3)"),
    (FALLS, False, "differs", "0.1 -> 0.2 -> 0.3 (amplitude=1, amplitude=2, amplitude=3)"),
    (BELOW, False, "differs", "0.1 (amplitude=1), 0.2 (amplitude=2), 0.3 (amplitude=3) vs bound 0.25"),
    (RATIO, False, "differs", "ratio 0 (amplitude=1), 15 (amplitude=2), 23.33 (amplitude=3) vs bound 10"),
], ids=["agrees", "trend differs", "bound differs", "ratio differs"])
def test_a_claim_with_matching_cases_agrees_or_differs(claim, agrees, status, measured):
    result = evaluate_claim(claim, ENTRIES)
    assert (result.agrees, result.status, result.measured) == (agrees, status, measured)


@pytest.mark.parametrize("claim, entries, measured", [
    (GROWS, ENTRIES[3:], "no matching case"),
    (BELOW, ENTRIES[:3], "no matching case"),
    (RATIO, ENTRIES[:3], "no matching pair of cases"),
    (GROWS, ENTRIES[1:2] + ENTRIES[3:], "one matching case (controller-PI_amplitude-2): a trend needs two"),
], ids=["trend, no case", "bound, no case", "ratio, no pair", "trend, one case"])
def test_a_claim_no_case_of_the_run_matches_is_not_evaluated(claim, entries, measured):
    result = evaluate_claim(claim, entries)
    assert (result.agrees, result.status, result.measured) == (None, "not evaluated", measured)


def test_the_report_marks_a_claim_not_evaluated_and_counts_it_apart(tmp_path):
    scenario = load_scenario("ch3_2_step")
    claims = [ClaimResult(GROWS, "0 -> 7", True), ClaimResult(FALLS, "0.1 -> 0.3", False),
              ClaimResult(BELOW, "no matching case", None)]
    report = render_report([ScenarioRun(scenario, tmp_path / scenario.id, [], claims, [])], tmp_path)
    assert "1 scenario(s), 1 of 3 thesis claims reproduced (1 not evaluated: no case of the run matches them)." \
        in report
    assert "| overshoot_pct | PI overshoot grows with the amplitude | 0 -> 7 | yes |" in report
    assert "| overshoot_pct | PI-AW overshoot falls with the amplitude | 0.1 -> 0.3 | **no** |" in report
    assert "| overshoot_pct | PI-AW overshoot below 0.25 % | no matching case | not evaluated |" in report


def test_a_report_with_every_claim_evaluated_says_so_plainly(tmp_path):
    scenario = load_scenario("ch3_2_step")
    report = render_report([ScenarioRun(scenario, tmp_path / scenario.id, [], [ClaimResult(GROWS, "0 -> 7", True)],
                                        [])], tmp_path)
    assert "1 scenario(s), 1 of 1 thesis claims reproduced.\n" in report


def test_the_api_reports_the_claims_a_subset_of_cases_cannot_evaluate(design_fmus):
    """One PI-AW case of ch3_2_step: the PI claims match no case and the PI-AW trend has one case."""
    scenario = load_scenario("ch3_2_step")
    result = tcpa_fmi.run(scenario, cases=["controller-PI-AW_amplitude-6"], fmu_dir=design_fmus)
    assert len(result.claims) == len(scenario.claims)
    alone = evaluate_claims(scenario, [{"case": "controller-PI-AW_amplitude-6", "controller": "PI-AW",
                                        "amplitude": 6, "metrics": result.metrics["controller-PI-AW_amplitude-6"]}])
    assert [c.status for c in result.claims] == [c.status for c in alone]
    for c in result.claims:
        where = c.claim.where
        if where.get("controller") == "PI-AW" and (c.claim.check in ("below", "above")):
            assert c.status == "agrees", (c.claim.thesis, c.measured)
        else:
            assert c.status == "not evaluated" and c.agrees is None, (c.claim.thesis, c.measured)


@pytest.mark.parametrize("claim, pi, aw, agrees", [
    (RATIO, [20.0, 30.0, 40.0], [1.0, 2.0, 3.0], True),  # ratios 20, 15, 13.3 above 10
    (RATIO, [20.0, 30.0, 40.0], [1.0, 0.0, 3.0], True),  # a zero denominator is an infinite ratio
    (RATIO, [20.0, 30.0, 40.0], [1.0, 2.0, 5.0], False),  # 8 is not above 10
    (RATIO, [20.0, float("nan"), 40.0], [1.0, 2.0, 3.0], False),  # NaN fails
    (GROWS, [1.0, 1.0, 2.0], [0.0, 0.0, 0.0], True),  # never falls, ends higher
    (GROWS, [1.0, 1.0, 1.0], [0.0, 0.0, 0.0], False),  # flat: does not end higher
    (GROWS, [1.0, float("nan"), 2.0], [0.0, 0.0, 0.0], False),
    (BELOW, [9.0, 9.0, 9.0], [0.1, 0.2, 0.24], True),
    (BELOW, [9.0, 9.0, 9.0], [0.1, float("nan"), 0.2], False),
], ids=["ratio above", "zero denominator", "one ratio below", "ratio nan", "grows", "flat", "trend nan", "below",
        "below nan"])
def test_a_claim_holds_by_its_check_on_hand_values(claim, pi, aw, agrees):
    entries = [entry("PI", a + 1, v) for a, v in enumerate(pi)] + [entry("PI-AW", a + 1, v) for a, v in enumerate(aw)]
    assert evaluate_claim(claim, entries).agrees is agrees
