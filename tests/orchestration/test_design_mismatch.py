"""No silent mismatch: the warning for a controller designed for another plant, relative events, --preset/--set."""

from __future__ import annotations

import pytest

from orchestration.design.mismatch import mismatch_warnings
from orchestration.errors import ScenarioError
from orchestration.scenario import load_scenario, resolve_scaled_events
from orchestration.scenario_settings import scenario_with

OWN = "[plant]\norder = 1\na0 = 0.6\na1 = 0.0\na2 = 0.0\nb0 = 0.35\nb1 = 0.0\nb2 = 0.0\n"


@pytest.fixture
def own(tmp_path):
    path = tmp_path / "own.toml"
    path.write_text(OWN)
    return str(path)


def test_the_thesis_runs_carry_no_warning():
    for scenario in ("ch3_3_dob", "ch3_4_step", "ch3_2_step", "ch3_4_lambda"):
        assert mismatch_warnings(load_scenario(scenario)) == []


def test_dob_on_another_plant_names_the_controller_what_it_keeps_and_the_fix(own):
    warnings = mismatch_warnings(load_scenario("ch3_3_dob"), {"plant": own})
    assert len(warnings) == 1
    text = warnings[0]
    assert "controller 'controller' (DobPiController, preset ch3_3)" in text
    assert "a = 0.1399, b = 0.09062, Tc = 0.1, Kp = 25, Ki = 2" in text
    assert "a0 0.1399 -> 0.6, b0 0.09062 -> 0.35" in text
    assert f"tcpa-fmi design {own} --controller dob -o controller.toml" in text


def test_imc_on_another_plant_and_set_override_of_the_plant(own):
    assert len(mismatch_warnings(load_scenario("ch3_4_step"), {"plant": own})) == 1
    assert len(mismatch_warnings(load_scenario("ch3_4_step"), overrides={"plant.a0": 50.0})) == 1


def test_a_designed_controller_on_its_own_plant_is_silent(tmp_path, own):
    ctrl = tmp_path / "ctrl.toml"
    ctrl.write_text("[pi]\nKp = 10.0\nKi = 6.0\n\n[design]\nkind = \"pi-aw\"\nfmu = \"PiController\"\n"
                    "plant_source = \"own\"\n\n[design.plant]\norder = 1\na0 = 0.6\nb0 = 0.35\n")
    scenario = load_scenario("ch3_2_step")
    assert mismatch_warnings(scenario, {"plant": own, "controller": str(ctrl)}) == []
    [text] = mismatch_warnings(scenario, {"controller": str(ctrl)})
    assert "keeps Kp = 10, Ki = 6" in text and "order 1 -> 3" in text


def test_the_cooling_change_is_relative():
    thesis = load_scenario("ch3_3_dob").events[0].values
    assert thesis == {"plant.a0": 0.3248, "plant.b0": 0.07245}  # exactly ch3_3_forced: the reference stays valid


def test_the_cooling_change_follows_the_users_plant(own):
    event = resolve_scaled_events(load_scenario("ch3_3_dob"), {"plant": own}).events[0].values
    assert event["plant.a0"] == pytest.approx(0.6 * 0.3248 / 0.1399, rel=1e-12)
    assert event["plant.b0"] == pytest.approx(0.35 * 0.07245 / 0.09062, rel=1e-12)
    overridden = resolve_scaled_events(load_scenario("ch3_3_dob"), overrides={"plant.a0": 1.0}).events[0].values
    assert overridden["plant.a0"] == pytest.approx(0.3248 / 0.1399, rel=1e-12)


def test_a_malformed_relative_event_names_the_field(tmp_path):
    text = (load_scenario("ch3_3_dob").path.read_text()
            .replace('{ scale = 2.3216583273766975 }', '{ scale = "x" }'))
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"events\[0\]\.set\.plant\.a0.*scale"):
        load_scenario(path)


def test_preset_and_set_for_sweep_and_export_keep_case_settings_over_presets(own, tmp_path):
    ctrl = tmp_path / "ctrl.toml"
    ctrl.write_text("[pi]\nKp = 10.0\nKi = 6.0\nanti_windup = false\n")
    scenario = scenario_with(load_scenario("ch3_2_step"), {"plant": own, "controller": str(ctrl)},
                             {"controller.Kp": 12.0})
    assert scenario.components["plant"].preset == own
    assert scenario.components["controller"].preset == str(ctrl)
    assert scenario.components["controller"].parameters["Kp"] == 12.0
    cases = {c.name: c.settings for c in scenario.cases()}
    assert cases["controller-PI-AW_amplitude-1"]["controller.anti_windup"] is True  # the case still applies
    assert "controller.Kp" not in cases["controller-PI-AW_amplitude-1"]
    literal = scenario_with(load_scenario("ch3_2_step"), overrides={"controller.Ki": 5.0})
    assert {c.settings.get("controller.Ki") for c in literal.cases()} == {None, 5.0}  # --set beats the case's 1600
    with pytest.raises(ScenarioError, match="unknown component"):
        scenario_with(load_scenario("ch3_2_step"), {"nope": own})
