"""The ch3_2 thesis scenarios reproduce the claims of Figs. 14-17 (SPEC 3, 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.orchestration.claims import evaluate_claims
from tcpa_fmi.orchestration.runner import run_scenario
from tcpa_fmi.orchestration.scenario import load_scenario

AMPLITUDES = [1, 2, 3, 4, 5, 6]


@pytest.fixture(scope="module")
def step_run(fmu_dir, tmp_path_factory):
    scenario = load_scenario("ch3_2_step")
    return run_scenario(scenario, fmu_dir, tmp_path_factory.mktemp("ch3_2_step"), figures=False)


@pytest.fixture(scope="module")
def pulse_run(fmu_dir, tmp_path_factory):
    scenario = load_scenario("ch3_2_pulse")
    return run_scenario(scenario, fmu_dir, tmp_path_factory.mktemp("ch3_2_pulse"), figures=False)


def overshoots(run, controller: str) -> list[float]:
    by_amplitude = {e["amplitude"]: e["metrics"]["overshoot_pct"] for e in run.entries if e["controller"] == controller}
    return [by_amplitude[a] for a in AMPLITUDES]


def test_pi_overshoot_grows_with_amplitude_and_exceeds_5pct_at_6pct(step_run):
    """At 1 and 2 % the loop never saturates (u_c <= 100 V^2), so PI has no windup and no
    overshoot; from 3 % on, where it saturates, the overshoot grows strictly."""
    values = overshoots(step_run, "PI")
    assert all(b >= a for a, b in zip(values, values[1:])), values
    positive = [v for v in values if v > 0]
    assert len(positive) >= 4 and all(b > a for a, b in zip(positive, positive[1:])), values
    assert values[-1] > 5.0, values


def test_pi_aw_overshoot_stays_below_half_a_percent(step_run):
    values = overshoots(step_run, "PI-AW")
    assert max(values) < 0.5, values


def test_pi_aw_never_overshoots_more_than_pi(step_run):
    pairs = list(zip(overshoots(step_run, "PI-AW"), overshoots(step_run, "PI")))
    assert all(aw <= p for aw, p in pairs), pairs
    assert all(aw < p for aw, p in pairs if p > 0.5), pairs


def test_every_ch3_2_step_claim_agrees(step_run):
    results = evaluate_claims(step_run.scenario, step_run.entries)
    assert len(results) == len(step_run.scenario.claims) > 0
    failed = [(c.claim.thesis, c.measured) for c in results if not c.agrees]
    assert not failed, failed


def test_every_ch3_2_pulse_claim_agrees(pulse_run):
    results = evaluate_claims(pulse_run.scenario, pulse_run.entries)
    assert len(results) == len(pulse_run.scenario.claims) > 0
    failed = [(c.claim.thesis, c.measured) for c in results if not c.agrees]
    assert not failed, failed


def test_no_steady_state_error_in_a_60s_run(fmu_dir, tmp_path):
    text = Path(load_scenario("ch3_2_step").path).read_text(encoding="utf-8")
    replacements = [
        ("stop_time = 20.0", "stop_time = 60.0"),
        ('PI-eq15-literal = { "controller.anti_windup" = true, "controller.Ki" = 1600.0 }\n', ""),
        ("values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]", "values = [1.0, 6.0]"),  # the extremes, to keep the run short
    ]
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "ch3_2_step_60s.toml"
    path.write_text(text, encoding="utf-8")
    scenario = load_scenario(path)
    assert scenario.stop_time == 60.0
    run = run_scenario(scenario, fmu_dir, tmp_path / "out", figures=False)
    assert {(e["controller"], e["amplitude"]) for e in run.entries} == {
        ("PI", 1), ("PI", 6), ("PI-AW", 1), ("PI-AW", 6)}
    for entry in run.entries:
        data = np.genfromtxt(run.out_dir / f"{entry['case']}.csv", delimiter=",", names=True)
        assert data["time"][-1] == pytest.approx(60.0)
        error = abs(data["referencer"][-1] - data["planty"][-1])
        assert error < 1e-3, (entry["case"], error)
