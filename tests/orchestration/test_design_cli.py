"""`tcpa-fmi design`: the thesis's numbers, the verification on the FMUs, bad input and infeasible targets."""

from __future__ import annotations

import math
import tomllib

import control as ct
import numpy as np
import pytest

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.controller_design import Targets, design
from tcpa_fmi.orchestration.controller_design.mismatch import mismatch_warnings
from tcpa_fmi.orchestration.controller_design.margins import loop_margins
from tcpa_fmi.orchestration.controller_design.methods import design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.simulation import StepEvaluator, itae_sum
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.presets import load_preset
from tests.conftest import REPO

THESIS_DOB_POLES = "-0.07786788363774036,-2.32753211636226"


def _design(args, fmus, capsys=None):
    code = main(["design", *args, "--fmu-dir", str(fmus), "--no-bench"])
    return code


def test_pid2dof_reproduces_the_thesis_gains(design_fmus, tmp_path):
    out = tmp_path / "pid.toml"
    assert _design(["ch4_2", "--controller", "pid2dof", "-o", str(out)], design_fmus) == 0
    result = design("ch4_2", "pid2dof", fmu_dir=design_fmus, bench=False)
    d = result.design.details
    assert (round(d["Kp"], 3), round(d["Ki"], 2), round(d["Kd"], 4)) == (81.010, 362.84, 4.0305)
    table = load_preset(out, "pid2dof")
    assert table["p1_re"] == pytest.approx(-10.5 / math.sqrt(2)) and table["p3_re"] == -10.5
    assert table["Ts_r"] == 0.01 and table["Tf"] == pytest.approx(0.005)
    assert result.verification.margins.stable
    written = tomllib.loads(out.read_text())["design"]
    assert written["plant"] == {"b0": 3.19045, "a1": 12.49, "a0": 7.709} and written["benches"] == ["ch4_2_bench"]
    assert mismatch_warnings(load_scenario("ch4_2_2dof"), {"controller": str(out)}) == []  # the thesis's bench


def test_dob_with_the_poles_of_the_thesis_gains_gives_them_back(design_fmus, tmp_path):
    out = tmp_path / "dob.toml"
    assert _design(["ch3_3_standing", "--controller", "dob", f"--poles={THESIS_DOB_POLES}", "-o", str(out)],
                   design_fmus) == 0
    table = load_preset(out, "dob")
    assert table["Kp"] == pytest.approx(25.0, rel=1e-9) and table["Ki"] == pytest.approx(2.0, rel=1e-9)
    assert (table["a"], table["b"], table["Tc"]) == (0.1399, 0.09062, pytest.approx(0.1))
    design_table = tomllib.loads(out.read_text())["design"]
    assert design_table["kind"] == "dob" and design_table["plant"] == {"order": 1, "a0": 0.1399, "b0": 0.09062}
    assert design_table["targets"]["poles_re"] == pytest.approx([-0.07786788363774036, -2.32753211636226])


def test_imc_lambda_from_the_rise_time_of_section_3_4(design_fmus):
    result = design("ch3_4", "imc", Targets(rise_time=2.110), fmu_dir=design_fmus, bench=False)
    assert result.design.params["lambda"] == pytest.approx(0.5, abs=2e-4)
    # on the nominal plant, without saturation, the FMU loop rises as F: 4.22 lambda (the 1 % step)
    assert result.verification.rows[0]["rise_time_s"] == pytest.approx(2.110, rel=0.01)


def test_thesis_pi_aw_gains_on_ch3_2_give_the_itae_of_spec_7(design_fmus):
    base = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets())
    with StepEvaluator(base, (1.0, 2.0, 3.0, 4.0, 5.0, 6.0), design_fmus) as ev:
        rows = ev.evaluate({"Kp": 80.0, "Ki": 20.0})
    assert itae_sum(rows) == pytest.approx(21.85, rel=1e-3)
    assert max(r["overshoot_pct"] for r in rows) < 0.01
    assert rows[-1]["saturation_time_s"] > rows[0]["saturation_time_s"]


@pytest.mark.filterwarnings("ignore:stability_margins")
def test_margins_agree_with_python_control_computed_independently():
    d = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets()).with_params(Kp=80.0, Ki=20.0)
    m = loop_margins(d)
    Ts = 0.001
    g = ct.c2d(ct.tf([94.44], [1.0, 92.5, 2269.0, 836.9]), Ts, "zoh")
    c = ct.tf([80.0, 20.0 * Ts - 80.0], [1.0, -1.0], Ts)  # Kp + Ki Ts/(z - 1)
    gm, pm, wpc, wgc = ct.margin(c * g)  # phase crossover, then gain crossover
    assert m.phase_margin_deg == pytest.approx(pm, abs=0.05)
    assert m.crossover_rad_s == pytest.approx(wgc, rel=1e-3)
    assert m.gain_margin_db == pytest.approx(20 * np.log10(gm), abs=0.05)
    w = np.logspace(-3, np.log10(np.pi / Ts), 20000)
    s = 1 / (1 + (c * g)(np.exp(1j * w * Ts)))
    assert m.ms == pytest.approx(np.max(np.abs(s)), rel=1e-3)
    assert m.max_ks == pytest.approx(np.max(np.abs(c(np.exp(1j * w * Ts)) * s)), rel=1e-3)
    assert m.delay_margin_s == pytest.approx(np.radians(pm) / wgc, rel=1e-3)


def test_infeasible_settling_time_exits_1_and_writes_nothing(design_fmus, tmp_path, capsys):
    out = tmp_path / "sub" / "pi.toml"
    report = tmp_path / "report"
    code = _design(["ch3_2", "--controller", "pi-aw", "--settling-time", "0.5", "-o", str(out), "--report",
                    str(report)], design_fmus)
    err = capsys.readouterr().err
    assert code == 1
    assert "settling_time_2pct_s <= 0.5 not met: best reached" in err and "the saturation alone needs" in err
    assert not out.exists() and not report.exists() and not (tmp_path / "sub").exists()


def test_best_effort_writes_the_design_with_the_failed_target_marked(design_fmus, tmp_path):
    out = tmp_path / "pi.toml"
    assert _design(["ch3_2", "--controller", "pi-aw", "--settling-time", "0.5", "--best-effort", "-o", str(out)],
                   design_fmus) == 0
    assert tomllib.loads(out.read_text())["design"]["failed"] == ["settling_time_2pct_s"]
    assert list(tmp_path.iterdir()) == [out]  # no temporary file left behind


@pytest.mark.parametrize("plant_text, args, message", [
    ("[plant]\norder = 1\na0 = 0.6\n", ["--controller", "pi"], "[plant].b0 is missing"),
    ("[plant]\norder = 1\na0 = 0.6\nb0 = \"x\"\n", ["--controller", "pi"], "[plant].b0 = 'x' must be a finite number"),
    ("[plant]\norder = 3\na0 = -1.0\na1 = 2.0\na2 = 3.0\nb0 = 1.0\n", ["--controller", "imc"], "unstable"),
    ("[plant]\norder = 2\na0 = 2.0\na1 = 3.0\nb0 = 1.0\nb1 = -1.0\n", ["--controller", "imc"],
     "[plant]: zero at s = 1 is not in the open left half plane (G_D^-1 unstable)"),
    ("[plant]\norder = 1\na0 = 0.6\nb0 = 0.35\n", ["--controller", "pid2dof"], "pid2dof needs b0/(s^2"),
    ("[plant]\norder = 1\na0 = 0.6\nb0 = 0.35\n", ["--controller", "pi", "--poles=-1,x"], "--poles"),
    ("[plant]\norder = 1\na0 = 0.6\nb0 = 0.35\n", ["--controller", "pi", "--poles=0.5,-1"], "open left half"),
    ("[plant]\norder = 1\na0 = 0.6\nb0 = 0.35\n", ["--controller", "pi", "--settling-time=-1"],
     "--settling-time = -1.0"),
], ids=["missing-b0", "string-b0", "imc-unstable", "imc-non-minimum-phase", "pid2dof-order", "malformed-poles", "unstable-poles",
        "negative-settling"])
def test_bad_input_exits_2_naming_file_field_value(design_fmus, tmp_path, capsys, plant_text, args, message):
    plant = tmp_path / "own.toml"
    plant.write_text(plant_text)
    out = tmp_path / "ctrl.toml"
    assert _design([str(plant), *args, "-o", str(out)], design_fmus) == 2
    err = capsys.readouterr().err
    assert message in err
    if "own.toml" not in message and "poles" not in message and "settling" not in message:
        assert str(plant) in err
    assert not out.exists()


def test_report_has_json_markdown_and_figures(design_fmus, tmp_path):
    report = tmp_path / "report"
    assert _design(["ch3_3_standing", "--controller", "pi", "--overshoot", "0.5", "--report", str(report)],
                   design_fmus) == 0
    import json

    data = json.loads((report / "design.json").read_text())
    margins = data["verification"]["margins"]
    assert set(margins) >= {"gain_margin_db", "phase_margin_deg", "delay_margin_s", "ms", "max_ks",
                            "crossover_rad_s", "closed_loop_poles"}
    steps = data["verification"]["steps"]
    assert [s["amplitude"] for s in steps] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert {"overshoot_pct", "rise_time_s", "settling_time_2pct_s", "steady_state_error", "saturation_time_s",
            "itae"} <= set(steps[0])
    assert data["verification"]["targets"][1] == {"name": "overshoot_pct", "target": 0.5,
                                                  "measured": pytest.approx(max(s["overshoot_pct"] for s in steps)),
                                                  "passed": True, "note": ""}
    assert "| overshoot_pct | 0.5 |" in (report / "design.md").read_text()
    assert all((report / f).stat().st_size > 1000 for f in ("bode.png", "sensitivity.png", "steps.png"))


@pytest.mark.parametrize("kind, table", [("pi", "pi"), ("pi-aw", "pi")], ids=["pi", "pi-aw"])
def test_pi_kinds_with_the_poles_of_section_3_3_give_kp_25_ki_2(design_fmus, tmp_path, kind, table):
    out = tmp_path / "pi.toml"
    assert _design(["ch3_3_standing", "--controller", kind, f"--poles={THESIS_DOB_POLES}", "-o", str(out)],
                   design_fmus) == 0
    values = load_preset(out, table)
    assert values["Kp"] == pytest.approx(25.0, rel=1e-9) and values["Ki"] == pytest.approx(2.0, rel=1e-9)
    assert values["anti_windup"] is (kind == "pi-aw")


@pytest.mark.parametrize("plant, kind, count", [("ch4_2", "pid2dof", 1), ("ch3_3_standing", "dob", 1),
                                                ("ch3_4", "imc", 2), ("ch3_2", "pi-aw", 0)],
                         ids=["4.2.3", "3.3.2", "3.4", "none"])
def test_the_thesis_design_statements_agree(plant, kind, count):
    from tcpa_fmi.orchestration.controller_design.thesis import thesis_claims

    claims = thesis_claims(design_controller(kind, load_plant(plant, kind), Targets()))
    assert len(claims) == count and all(c.agrees for c in claims)


def test_claim_3_3_2_is_the_thesis_closed_loop_polynomial_of_the_carried_gains():
    """s^2 + (a + b Kp) s + b Ki of the thesis's plant 0.09062/(s + 0.1399) (eq. 29, section 3.3.2) with the gains
    the DobPiController FMU starts from (preset ch3_3, read as a file) is s^2 + 2.4054 s + 0.18124; the claim
    says so, and says it differs for other gains."""
    from tcpa_fmi.orchestration.controller_design.thesis import dob_polynomial_claim, thesis_claims

    with open(REPO / "tcpa_fmi" / "presets" / "ch3_3.toml", "rb") as f:
        gains = {k: v["value"] for k, v in tomllib.load(f)["dob"].items()}
    a, b = 0.1399, 0.09062  # section 3.3.2, standing air
    polynomial = np.polyadd(np.polymul([1.0, a], [1.0, 0.0]), b * np.array([gains["Kp"], gains["Ki"]]))
    np.testing.assert_allclose(polynomial, [1.0, 2.4054, 0.18124], rtol=0, atol=5e-6)
    (claim,) = thesis_claims(design_controller("dob", load_plant("ch3_3_standing", "dob"), Targets()))
    assert claim.agrees and "s^2 + 2.4054 s + 0.18124" in claim.measured
    assert "Kp = 25, Ki = 2 " in claim.measured
    assert not dob_polynomial_claim(a, b, gains["Kp"] * 0.96, gains["Ki"]).agrees
    assert not dob_polynomial_claim(a, b, gains["Kp"], gains["Ki"] * 1.01).agrees
    assert not dob_polynomial_claim(a * 1.01, b, gains["Kp"], gains["Ki"]).agrees
