"""`tcpa-fmi design --tune --robust`: trained on the drawn plants and the box's corners, validated on a fresh draw.

The box: ch3_2's a0 and b0 within +/- 30 %, steps of 1 and 6 %, overshoot <= 0.5 %.  The method's PI-AW
design overshoots at corners of this box.  Measured at seed 1 with 200 validation plants (seed 2): tuned on
4 drawn plants and the 4 corners every target passes on 200 of 200 (Clopper-Pearson lower bound 0.9851);
tuned on the 4 drawn plants alone the overshoot passes on 153 of 200 (bound 0.7104) and |K S| on 162 of 200.
"""

from __future__ import annotations

import math
import re
import tomllib

import pytest
from scipy.stats import binomtest

from tcpa_fmi.orchestration import api
from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.controller_design import Targets
from tcpa_fmi.orchestration.controller_design.methods import design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.simulation import StepEvaluator, worst
from tcpa_fmi.orchestration.controller_design.tuning import box_corners, draw_plants

ROBUST = ("plant.a0=pct:30", "plant.b0=pct:30")
AMPLITUDES = (1.0, 6.0)
VALIDATE = 200


def clopper_pearson_low(passed: int, count: int, confidence: float = 0.95) -> float:
    return binomtest(passed, count, alternative="greater").proportion_ci(confidence_level=confidence,
                                                                         method="exact").low


def test_the_box_corners_are_every_range_end_combined():
    d = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets())
    corners = box_corners(d, ("plant.a0=pct:30", "plant.b0=uniform:80,100", "plant.a1=normal:2269,10"))
    a0 = 836.9
    assert corners == [{"a0": pytest.approx(a0 * f), "b0": b, "a1": 2269.0} for f in (0.7, 1.3) for b in (80.0, 100.0)]


def test_the_validation_draw_is_fresh_and_reproducible_by_seed():
    d = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets())
    training = draw_plants(d, ROBUST, 4, seed=1) + box_corners(d, ROBUST)
    fresh = draw_plants(d, ROBUST, VALIDATE, seed=2)
    assert len(fresh) == VALIDATE
    assert not any(plant == seen for plant in fresh for seen in training)
    assert draw_plants(d, ROBUST, VALIDATE, seed=2) == fresh
    assert draw_plants(d, ROBUST, VALIDATE, seed=3) != fresh


def test_with_the_corners_the_robust_design_passes_its_validation_draw(design_fmus, tmp_path):
    method = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets(overshoot_pct=0.5), AMPLITUDES)
    with StepEvaluator(method, AMPLITUDES, design_fmus) as ev:
        overshoots = [worst(ev.evaluate(plant=corner), "overshoot_pct") for corner in box_corners(method, ROBUST)]
    assert max(overshoots) > 0.5, overshoots  # the method's design fails corners of the box

    out = tmp_path / "robust.toml"
    result = api.design("ch3_2", "pi-aw", out=out, targets=Targets(overshoot_pct=0.5), amplitudes=AMPLITUDES,
                        fmu_dir=design_fmus, tune=True, bench=False, robust=ROBUST, samples=4, seed=1,
                        validate=VALIDATE, workers=2, max_evaluations=40)
    robust = result.tuning["robust"]
    assert robust["training"] == {"seed": 1, "drawn": 4, "corners": 4, "plants": 8}
    assert result.tuning["plants"] == 8
    assert robust["validation_samples"] == VALIDATE and robust["validation_seed"] == 2
    assert robust["plants"] == draw_plants(result.design, ROBUST, VALIDATE, seed=2)
    assert robust["failed"] == []
    # eps = beta = 0.05, two design variables (Kp, Ki): (2/eps)(ln(1/beta) + d) = 199.83
    assert robust["scenario_samples"] == math.ceil(2 / 0.05 * (math.log(1 / 0.05) + 2)) == 200
    written = tomllib.loads(out.read_text())["design"]["validation"]
    assert written["samples"] == VALIDATE and written["training_corners"] == 4
    for name in ("stable", "overshoot_pct", "ms", "max_ks"):
        target = written[name]
        assert target["lower_bound"] >= 0.95, (name, target)
        assert target["lower_bound"] == pytest.approx(clopper_pearson_low(target["passed"], target["count"]),
                                                      rel=1e-12)
        assert target["pass_rate"] == target["passed"] / VALIDATE
        assert set(target["worst_plant"]) == {"a0", "b0"}
    assert written["overshoot_pct"]["worst"] <= 0.5
    assert "failed" not in tomllib.loads(out.read_text())["design"]


def test_without_the_corners_four_samples_fail_the_validation_and_write_nothing(design_fmus, tmp_path, capsys):
    out = tmp_path / "robust.toml"
    code = main(["design", "ch3_2", "--controller", "pi-aw", "--tune", "--overshoot", "0.5", "--amplitudes", "1,6",
                 "--robust", ROBUST[0], "--robust", ROBUST[1], "--samples", "4", "--no-corners", "--seed", "1",
                 "--validate", str(VALIDATE), "--workers", "2", "--max-evaluations", "40", "--no-bench",
                 "--fmu-dir", str(design_fmus), "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 1
    assert not out.exists()
    err = " ".join(captured.err.split())
    found = re.search(r"target overshoot_pct \(<= 0\.5\) robust pass rate (\d+)/(\d+): lower bound ([0-9.]+) < 0\.95 "
                      r"\(Clopper-Pearson at 0\.95\); worst plant a0 = ([0-9.e+-]+), b0 = ([0-9.e+-]+): "
                      r"overshoot_pct ([0-9.e+-]+)", err)
    assert found, err
    passed, count, bound = int(found[1]), int(found[2]), float(found[3])
    assert count == VALIDATE and passed < count
    assert bound == pytest.approx(clopper_pearson_low(passed, count), abs=5e-5)  # printed to 4 decimals
    assert bound < 0.95 and float(found[6]) > 0.5
    plant = {"a0": float(found[4]), "b0": float(found[5])}
    assert 0.7 * 836.9 <= plant["a0"] <= 1.3 * 836.9 and 0.7 * 94.44 <= plant["b0"] <= 1.3 * 94.44
    assert "N >= 200" in " ".join(captured.out.split())  # the scenario approach's N beside the N used
