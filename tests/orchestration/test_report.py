"""The reproduction report (``report.md``): claim tables and per-case tables of every scenario."""

from __future__ import annotations

from tcpa_fmi.orchestration.claims import ClaimResult
from tcpa_fmi.orchestration.fra import FraPoint, fra_entries
from tcpa_fmi.orchestration.report import render_report
from tcpa_fmi.orchestration.runner import ScenarioRun
from tcpa_fmi.orchestration.scenario import Claim, load_scenario


def fra_points() -> list[FraPoint]:
    """Two conditions of three frequencies each; the gain and coherence tell them apart."""
    return [FraPoint(amplitude, offset, f, gain_db=offset * 10 - 20 * k, phase_deg=-45.0 * k, coherence=0.999 - k / 100)
            for amplitude, offset in ((1.0, 2.0), (0.5, 4.0)) for k, f in enumerate((0.01, 0.1, 1.0))]


def report_of(scenario_id: str, entries: list[dict], tmp_path) -> str:
    scenario = load_scenario(scenario_id)
    claim = ClaimResult(Claim("a thesis statement", "gain_db", "increasing"), "1 -> 2", True)
    return render_report([ScenarioRun(scenario, tmp_path / scenario_id, entries, [claim], [])], tmp_path)


def test_fra_report_has_one_row_per_condition_with_its_figures(tmp_path):
    report = report_of("ch2_fra", fra_entries(fra_points()), tmp_path)
    assert "| case | min_coherence | gain_db_min_f | gain_db_max_f |" in report
    assert "| A-0.5_Voff-4 | 0.979 | 40 | 0 |" in report
    assert "| A-1_Voff-2 | 0.979 | 20 | -20 |" in report
    assert "| case |  |" not in report


def test_a_scenario_without_per_case_metrics_has_no_case_table(tmp_path):
    report = report_of("ch2_ident", [{"case": "nominal", "metrics": {}}], tmp_path)
    assert "| case |" not in report
    assert "| gain_db | a thesis statement | 1 -> 2 | yes |" in report


def test_step_scenario_report_lists_every_metric_of_every_case(tmp_path):
    scenario = load_scenario("ch3_2_step")
    names = [m.name for m in scenario.metrics]
    entries = [{"case": case.name, **case.labels, "metrics": {n: float(i) for i, n in enumerate(names)}}
               for case in scenario.cases()]
    report = render_report([ScenarioRun(scenario, tmp_path / scenario.id, entries, [], [])], tmp_path)
    assert "| case | " + " | ".join(names) + " |" in report
    for case in scenario.cases():
        assert f"| {case.name} | " + " | ".join(str(i) for i in range(len(names))) + " |" in report
