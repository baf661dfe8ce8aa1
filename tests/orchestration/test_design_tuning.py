"""`tcpa-fmi design --tune`: the constraints hold at the tuned point; `--robust` on a real dask cluster."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.controller_design import Targets, design
from tcpa_fmi.orchestration.controller_design.methods import design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.tuning import draw_plants, violation
from tcpa_fmi.orchestration.sweeps.sampling import draw_sample, parse_vary


def test_tuning_lowers_itae_and_keeps_every_constraint(design_fmus):
    result = design("ch3_2", "pi-aw", Targets(overshoot_pct=0.5), fmu_dir=design_fmus, tune=True, bench=False,
                    max_evaluations=40)
    before, after = result.initial_verification, result.verification
    bounds = result.tuning["constraints"]
    assert bounds["max_ks"] == pytest.approx(2.0 * before.margins.max_ks)  # default: twice the untuned design's
    assert bounds["ms"] == 2.0
    assert after.itae < 0.8 * before.itae
    assert max(r["overshoot_pct"] for r in after.rows) <= 0.5
    assert after.margins.ms <= 2.0
    assert after.margins.max_ks <= bounds["max_ks"] * 1.001  # the tuner's grid against the report's finer one
    assert result.tuning["evaluations"] <= 41 and result.tuning["evaluations_per_s"] > 0


def test_a_binding_noise_gain_bound_stops_the_gain(design_fmus):
    free = design("ch3_2", "pi-aw", Targets(), fmu_dir=design_fmus, bench=False)
    bound = 1.2 * free.verification.margins.max_ks
    result = design("ch3_2", "pi-aw", Targets(max_ks=bound), fmu_dir=design_fmus, tune=True, bench=False,
                    max_evaluations=30)
    assert result.verification.margins.max_ks <= bound * 1.001
    assert result.design.params["Kp"] <= 1.25 * free.design.params["Kp"]  # |KS| at high frequency ~ Kp
    assert [c.passed for c in result.verification.checks if c.name == "max_ks"] == [True]


def test_violation_is_zero_only_when_every_bound_holds():
    bounds = {"overshoot_pct": 0.5, "ms": 2.0, "max_ks": 50.0}
    ok = {"overshoot_pct": 0.4, "ms": 1.5, "max_ks": 49.0, "stable": True}
    assert violation(ok, bounds) == 0.0
    assert violation({**ok, "ms": 2.2}, bounds) == pytest.approx(0.1)
    assert violation({**ok, "overshoot_pct": 0.6}, bounds) == pytest.approx(0.2)
    assert violation({**ok, "stable": False}, bounds) == math.inf


def test_robust_plants_are_drawn_as_the_sweep_draws_them():
    d = design_controller("pi-aw", load_plant("ch3_2", "pi-aw"), Targets())
    plants = draw_plants(d, ("plant.a0=pct:20", "plant.b0=pct:20"), 3, seed=7)
    varies = (parse_vary("plant.a0=pct:20"), parse_vary("plant.b0=pct:20"))
    for i, plant in enumerate(plants):
        draws = draw_sample(varies, 7, i).draws
        assert plant == {"a0": pytest.approx(836.9 * draws[0]), "b0": pytest.approx(94.44 * draws[1])}


def test_robust_rejects_a_non_plant_parameter(design_fmus, tmp_path, capsys):
    code = main(["design", "ch3_2", "--controller", "pi-aw", "--tune", "--robust", "controller.Kp=pct:10",
                 "-o", str(tmp_path / "c.toml"), "--fmu-dir", str(design_fmus), "--no-bench"])
    assert code == 2 and "--robust" in capsys.readouterr().err
    assert not (tmp_path / "c.toml").exists()


@pytest.fixture
def dask_cluster(tmp_path):
    """A real `dask scheduler` and two `dask worker` processes (console scripts next to sys.executable)."""
    bin_dir = Path(sys.executable).parent
    scheduler_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(bin_dir / "dask"), "scheduler", "--scheduler-file", str(scheduler_file),
                               "--port", "0", "--dashboard-address", "127.0.0.1:0", "--host", "127.0.0.1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        for _ in range(2):
            procs.append(subprocess.Popen([str(bin_dir / "dask"), "worker", "--scheduler-file", str(scheduler_file),
                                           "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        import json

        from distributed import Client

        address = json.loads(scheduler_file.read_text())["address"]
        with Client(address) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_robust_tuning_on_a_dask_scheduler_with_two_workers(design_fmus, dask_cluster):
    result = design("ch3_2", "pi-aw", Targets(overshoot_pct=0.5), fmu_dir=design_fmus, tune=True, bench=False,
                    robust=("plant.a0=pct:20", "plant.b0=pct:20"), samples=4, scheduler=dask_cluster,
                    max_evaluations=6)
    t = result.tuning
    assert t["plants"] == 4 and t["robust"]["statistic"] == "worst case"
    if t["feasible"]:  # the worst of the 4 plants meets the constraints at the returned point
        after = t["figures_after"]
        assert after["overshoot_pct"] <= 0.5 and after["ms"] <= 2.0 and after["max_ks"] <= t["constraints"]["max_ks"]
    if t["figures_before"]["overshoot_pct"] <= 0.5:
        assert t["objective_after"] <= t["objective_before"]
    rates = t["robust"]["pass_rates"]
    assert set(rates) == {"stable", "overshoot_pct", "ms", "max_ks"}
    assert rates["stable"] == 1.0 and all(0.0 <= v <= 1.0 for v in rates.values())
    assert t["robust"]["validation_seed"] == 2  # a fresh draw, not the tuning plants
