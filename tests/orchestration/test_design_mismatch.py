"""No silent mismatch: the warning for a controller designed for another plant, relative events, --preset/--set."""

from __future__ import annotations

import math
import tomllib

import pytest

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.controller_design.mismatch import mismatch_warnings
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.errors import OverrideError
from tcpa_fmi.orchestration.scenario import load_scenario, parse_scenario
from tcpa_fmi.orchestration.start_values import StartValues, interfaces_from_tables, with_options
from tcpa_fmi.orchestration.sweeps import SweepSpec, parse_varies, run_serial, run_sweep
from tcpa_fmi.presets import load_preset

OWN = "[plant]\norder = 1\na0 = 0.6\na1 = 0.0\na2 = 0.0\nb0 = 0.35\nb1 = 0.0\nb2 = 0.0\n"


@pytest.fixture
def own(tmp_path):
    path = tmp_path / "own.toml"
    path.write_text(OWN)
    return str(path)


def test_the_thesis_runs_carry_no_warning():
    """ch4_2_2dof runs ch4_2's Pid2Dof on the bench ch4_2_bench, which its [design] names as meant to be tried on."""
    for scenario in ("ch3_3_dob", "ch3_4_step", "ch3_2_step", "ch3_4_lambda", "ch4_2_2dof"):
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


PAIR = {"force1": None, "force2": None, "mechanics": None}


def _pair_preset(tmp_path, b0_vy=5.0, a1_vy=10.0, a0_vy=4.0, force_fy=(2.58e4, 13.11, 2118.0), elements=2):
    path = tmp_path / "own_pair.toml"
    fb, fa1, fa0 = force_fy
    path.write_text(f"[force]\nb0_vy = {b0_vy!r}\na1_vy = {a1_vy!r}\na0_vy = {a0_vy!r}\nb0_fy = {fb!r}\n"
                    f"a1_fy = {fa1!r}\na0_fy = {fa0!r}\n\n[mechanics]\nb0_fy = 2.58e4\na1_fy = 13.11\n"
                    f"a0_fy = 2118.0\nelements = {elements}\nnoise_sigma = 0.0\nseed = 1\n")
    return {name: str(path) for name in PAIR}


def test_the_pair_voltage_model_is_g_vf_times_g_fy_over_elements_as_python_control_composes_it():
    """G_OL = G_VF G_FY / 2 of ch4_2_bench, composed by python-control from the FMUs' tables and reduced (the G_FY
    cancel): the b0/(s^2 + a1 s + a0) the warning compares, and for ch4_2 the thesis's G_VY/2 of [pid2dof]."""
    import control

    from tcpa_fmi.synthesis.pair import element_model

    for preset in ("ch4_2", "ch4_2_bench"):
        force, mech = load_preset(preset, "force"), load_preset(preset, "mechanics")
        g_vf = control.tf([force["b0_vy"]], [1, force["a1_vy"], force["a0_vy"]]) / control.tf(
            [force["b0_fy"]], [1, force["a1_fy"], force["a0_fy"]])
        g_fy = control.tf([mech["b0_fy"] / mech["elements"]], [1, mech["a1_fy"], mech["a0_fy"]])
        reduced = control.minreal(g_vf * g_fy, tol=1e-9, verbose=False)
        num, den = reduced.num[0][0], reduced.den[0][0]
        model = element_model(force, mech, mech["elements"])
        assert model.second_order
        assert list(model.num) == pytest.approx(list(num / den[0]), rel=1e-9)
        assert list(model.den) == pytest.approx(list(den / den[0]), rel=1e-9)
    thesis = element_model(load_preset("ch4_2", "force"), load_preset("ch4_2", "mechanics"), 2).coefficients()
    designed = load_preset("ch4_2", "pid2dof")
    assert thesis == pytest.approx({k: designed[k] for k in ("b0", "a1", "a0")}, rel=1e-12)


def test_pid2dof_on_another_pair_names_the_composed_model_and_the_fix(tmp_path):
    presets = _pair_preset(tmp_path)  # G_VY = 5/(s^2 + 10 s + 4): G_OL = 2.5/(s^2 + 10 s + 4)
    [text] = mismatch_warnings(load_scenario("ch4_2_2dof"), presets)
    assert "controller 'controller' (Pid2Dof, preset ch4_2) keeps b0 = 3.19045, a1 = 12.49, a0 = 7.709, " \
           "designed for the plant ch4_2" in text
    assert "this run's antagonistic pair 'force1', 'force2', 'mechanics' differs" in text
    assert "G_OL = G_VF G_FY/elements of each element: b0 3.19045 -> 2.5, a1 12.49 -> 10, a0 7.709 -> 4" in text
    assert f"fix: tcpa-fmi design {presets['force1']} --controller pid2dof -o controller.toml" in text


def test_pid2dof_set_on_the_bench_pair_is_compared_with_the_bench_and_the_design(tmp_path):
    scenario = load_scenario("ch4_2_2dof")
    [text] = mismatch_warnings(scenario, overrides={"force1.b0_vy": 7.0, "force2.b0_vy": 7.0})
    bench = load_preset("ch4_2_bench", "force")  # the bench's poles, b0 = 7 x 2.58e4/(2.58e4 x 2)
    assert (f"b0 3.19045 -> 3.5, a1 12.49 -> {bench['a1_vy']:g}, a0 7.709 -> {bench['a0_vy']:g}") in text
    assert "tcpa-fmi design PAIR.toml --controller pid2dof" in text  # the presets no longer hold the run's pair
    [single] = mismatch_warnings(scenario, overrides={"mechanics.elements": 1})
    assert f"G_OL = G_VF G_FY/elements of v1 (force1) = ({bench['b0_vy']:g})/(s^2 + {bench['a1_vy']:g} s + " \
           f"{bench['a0_vy']:g}); v2 (force2) does not act: mechanics.elements = 1; designed for G_OL = " \
           "(3.19045)/(s^2 + 12.49 s + 7.709)" in single
    assert mismatch_warnings(scenario, {"force1": "ch4_2", "force2": "ch4_2", "mechanics": "ch4_2"}) == []


def test_pid2dof_force_model_with_another_g_fy_gives_a_fourth_order_model_the_design_refuses(tmp_path, capsys):
    presets = _pair_preset(tmp_path, b0_vy=6.3809, a1_vy=12.49, a0_vy=7.709, force_fy=(2.58e4, 14.0, 2118.0))
    [text] = mismatch_warnings(load_scenario("ch4_2_2dof"), presets)
    # (6.3809/2.58e4)(s^2 + 14 s + 2118) (2.58e4/2) / ((s^2 + 12.49 s + 7.709)(s^2 + 13.11 s + 2118)), multiplied out
    assert "G_OL = G_VF G_FY/elements of v1 (force1) = (3.19045 s^2 + 44.6663 s + 6757.37)/(s^4 + 25.6 s^3 + " \
           "2289.45 s^2 + 26554.9 s + 16327.7)" in text
    out = tmp_path / "ctrl.toml"
    assert main(["design", presets["force1"], "--controller", "pid2dof", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{presets['force1']}: [force] G_FY (a1_fy = 14.0, a0_fy = 2118.0) is not the [mechanics] one" in err
    assert "is of order 4; pid2dof needs b0/(s^2 + a1 s + a0)" in err
    assert not out.exists()


def test_pid2dof_designed_for_the_users_pair_is_silent_on_it(design_fmus, tmp_path):
    presets = _pair_preset(tmp_path)
    ctrl = tmp_path / "ctrl.toml"
    assert main(["design", presets["force1"], "--controller", "pid2dof", "-o", str(ctrl),
                 "--fmu-dir", str(design_fmus)]) == 0
    designed = load_preset(ctrl, "pid2dof")
    assert (designed["b0"], designed["a1"], designed["a0"]) == (2.5, 10.0, 4.0)
    scenario = load_scenario("ch4_2_2dof")
    assert mismatch_warnings(scenario, {**presets, "controller": str(ctrl)}) == []
    assert len(mismatch_warnings(scenario, {"controller": str(ctrl)})) == 1  # and not on the thesis's bench


@pytest.mark.parametrize("command, failing", [
    (["run"], ["--fmu-dir", "EMPTY", "--out", "OUT"]),
    (["sweep"], ["--vary", "mechanics.b0_fy", "--samples", "2", "--fmu-dir", "EMPTY", "--out", "OUT"]),
    (["export-fmu"], ["--case", "no-such-case", "-o", "OUT/x.fmu", "--fmu-dir", "EMPTY"]),
], ids=["run", "sweep", "export-fmu"])
def test_run_sweep_and_export_fmu_print_the_pid2dof_warning_once(tmp_path, capsys, command, failing):
    """Each command prints the warning before its work (here stopped at once by a bad option, exit 2)."""
    presets = _pair_preset(tmp_path)
    (tmp_path / "EMPTY").mkdir()
    args = [a.replace("EMPTY", str(tmp_path / "EMPTY")).replace("OUT", str(tmp_path / "out")) for a in failing]
    options = [x for name, path in presets.items() for x in ("--preset", f"{name}={path}")]
    assert main([*command, "ch4_2_2dof", *options, *args]) == 2
    err = " ".join(capsys.readouterr().err.split())  # rich wraps the line at the console width
    assert err.count("warning: controller 'controller' (Pid2Dof, preset ch4_2) keeps b0 = 3.19045") == 1
    assert "b0 3.19045 -> 2.5, a1 12.49 -> 10, a0 7.709 -> 4" in err
    assert not (tmp_path / "out").exists()


def _cooling(scenario):
    """The resolved values of the first event of ``scenario``'s first case."""
    resolver = StartValues(scenario, interfaces_from_tables(scenario))
    return resolver.resolve(scenario.cases()[0]).events[0].values


def test_the_cooling_change_is_relative():
    scenario = load_scenario("ch3_3_dob")
    assert scenario.events[0].values == {} and set(scenario.events[0].scales) == {"plant.a0", "plant.b0"}
    assert _cooling(scenario) == {"plant.a0": 0.3248, "plant.b0": 0.07245}  # exactly ch3_3_forced


def test_the_cooling_change_follows_the_users_plant(own):
    event = _cooling(with_options(load_scenario("ch3_3_dob"), {"plant": own}))
    assert event["plant.a0"] == pytest.approx(0.6 * 0.3248 / 0.1399, rel=1e-12)
    assert event["plant.b0"] == pytest.approx(0.35 * 0.07245 / 0.09062, rel=1e-12)
    overridden = _cooling(with_options(load_scenario("ch3_3_dob"), overrides={"plant.a0": 1.0}))
    assert overridden["plant.a0"] == pytest.approx(0.3248 / 0.1399, rel=1e-12)


def _first_order_from_samples(y: tuple[float, float, float], u: float, h: float) -> tuple[float, float]:
    """(a0, b0) of b0/(s + a0) from three samples y_k, y_k+1, y_k+2 [%] of its response to u [V^2] held over
    steps of h [s]: y_k+1 = phi y_k + gamma u with phi = exp(-a0 h), gamma = b0 (1 - phi)/a0."""
    phi = (y[2] - y[1]) / (y[1] - y[0])
    a0 = -math.log(phi) / h
    gamma = (y[1] - phi * y[0]) / u
    return a0, gamma * a0 / (1.0 - phi)


def test_a_sweep_scales_each_drawn_plant_not_the_nominal_one(design_fmus, tmp_path):
    """ch3_3_dob's cooling change (its own [[events]]) in a sweep that draws the plant's a0 and b0, driven open
    loop by v = 2 V from 40 s (far from settled at 45 s: well-conditioned samples).  Three samples of y before and
    after 45 s give a0 and b0 back (the exact response of b0/(s + a0) to a held input); after the event they are
    each sample's drawn a0 x 0.3248/0.1399 and b0 x 0.07245/0.09062, not the nominal plant's 0.3248 and 0.07245."""
    data = tomllib.loads(load_scenario("ch3_3_dob").path.read_text())
    thesis = load_scenario("ch3_3_dob").components
    data.update(stop_time=45.01, claims=[], figures=[], record=["plant.u"], connections=[["reference.r", "plant.v"]])
    data["components"] = {"reference": {"fmu": "Reference", "preset": thesis["reference"].preset,
                                        "parameters": {"kind": "step", "start_time": 40.0, "offset": 0.0}},
                          "plant": {"fmu": "TcpaPlant", "preset": thesis["plant"].preset}}
    data["axes"] = {"amplitude": {"parameter": "reference.amplitude", "values": [2.0]}}  # v = 2 V, u = 4 V^2
    times = {"before": (44.998, 44.999, 45.0), "after": (45.0, 45.001, 45.002)}
    data["metrics"]["extra"] = {f"y_{when}_{i}": {"kind": "maximum", "window": [t - 2e-4, t + 2e-4]}  # y(t)
                                for when, ts in times.items() for i, t in enumerate(ts)}
    scenario = parse_scenario(tmp_path / "ch3_3_dob_open_loop.toml", data)
    assert scenario.events[0].scales == {"plant.a0": 0.3248 / 0.1399, "plant.b0": 0.07245 / 0.09062}
    spec = SweepSpec(scenario, parse_varies(["plant.a0=pct:30", "plant.b0=pct:30"]), samples=3, seed=7)
    rows = run_sweep(spec, design_fmus, tmp_path, executor=run_serial).rows
    assert len(rows) == 3 and not any(row["error"] for row in rows)
    drawn = [(row["values"]["plant.a0"], row["values"]["plant.b0"]) for row in rows]
    assert len(set(drawn)) == 3 and all(abs(a0 / 0.1399 - 1) > 1e-3 and abs(b0 / 0.09062 - 1) > 1e-3
                                        for a0, b0 in drawn)
    for row, (a0, b0) in zip(rows, drawn):
        samples = {when: tuple(row["metrics"][f"y_{when}_{i}"] for i in range(3)) for when in times}
        assert _first_order_from_samples(samples["before"], 4.0, 0.001) == pytest.approx((a0, b0), rel=1e-7)
        assert _first_order_from_samples(samples["after"], 4.0, 0.001) == pytest.approx(
            (a0 * 0.3248 / 0.1399, b0 * 0.07245 / 0.09062), rel=1e-7)


def test_a_malformed_relative_event_names_the_field(tmp_path):
    text = (load_scenario("ch3_3_dob").path.read_text()
            .replace('{ scale = 2.3216583273766975 }', '{ scale = "x" }'))
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"events\[0\]\.set\.plant\.a0.*scale"):
        load_scenario(path)


def test_preset_and_set_keep_case_settings_over_presets(own, tmp_path):
    ctrl = tmp_path / "ctrl.toml"
    ctrl.write_text("[pi]\nKp = 10.0\nKi = 6.0\nanti_windup = false\n")
    scenario = with_options(load_scenario("ch3_2_step"), {"plant": own, "controller": str(ctrl)},
                            {"controller.Kp": 12.0})
    assert scenario.components["plant"].preset == own
    assert scenario.components["controller"].preset == str(ctrl)
    assert scenario.overrides == {"controller.Kp": 12.0}
    resolver = StartValues(scenario, interfaces_from_tables(scenario))
    cases = {c.name: resolver.resolve(c).values["controller"] for c in scenario.cases()}
    assert cases["controller-PI-AW_amplitude-1"]["anti_windup"] is True  # the case still applies over the preset
    assert {values["Kp"] for values in cases.values()} == {12.0}  # --set over everything
    literal = with_options(load_scenario("ch3_2_step"), overrides={"controller.Ki": 5.0})
    resolver = StartValues(literal, interfaces_from_tables(literal))
    assert {resolver.resolve(c).values["controller"]["Ki"] for c in literal.cases()} == {5.0}  # over the case's
    with pytest.raises(ScenarioError, match="unknown component"):
        with_options(load_scenario("ch3_2_step"), {"nope": own})
    with pytest.raises(OverrideError, match="unknown component 'nope'"):
        with_options(load_scenario("ch3_2_step"), overrides={"nope.Kp": 1.0})
