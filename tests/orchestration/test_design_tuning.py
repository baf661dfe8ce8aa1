"""`tcpa-fmi design --tune`: the constraints hold at the tuned point; `--robust` on a real dask cluster."""

from __future__ import annotations

import math
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import control
import numpy as np
import pytest

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.controller_design import Targets, design
from tcpa_fmi.orchestration.controller_design.methods import design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.tuning import box_corners, draw_plants, violation
from tcpa_fmi.orchestration.sweeps.sampling import draw_sample, parse_vary
from tests.conftest import REPO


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


def sampled_pi_loop_margins(plant: dict[str, float], kp: float, ki: float) -> dict[str, float]:
    """Margins of the PI loop on ``plant`` (ch3_2's coefficients, some replaced) computed here with python-control.

    G(s) = b0/(s^3 + a2 s^2 + a1 s + a0) sampled with a ZOH at Ts = 1 ms, C(z) = Kp + Ki Ts/(z - 1) (the
    forward-Euler PI of eqs. 14-16), L = C G broken at the plant input; Ms = max |1/(1 + L)| and
    max |C/(1 + L)| over a dense grid of (0, pi/Ts].
    """
    with open(REPO / "tcpa_fmi" / "presets" / "ch3_2.toml", "rb") as f:
        values = {k: v["value"] for k, v in tomllib.load(f)["plant"].items()} | plant
    ts = 0.001
    g = control.sample_system(control.tf([values["b0"]], [1.0, values["a2"], values["a1"], values["a0"]]), ts, "zoh")
    c = control.tf([kp, ki * ts - kp], [1.0, -1.0], ts)
    loop = c * g
    gm, pm, *_ = control.stability_margins(loop)
    w = np.logspace(-3, math.log10(math.pi / ts), 20000)
    response = loop(np.exp(1j * w * ts))
    sensitivity = np.abs(1.0 / (1.0 + response))
    closed_poles = control.poles(control.feedback(loop, 1))
    return {"gain_margin_db": 20 * math.log10(gm) if np.isfinite(gm) else math.inf, "phase_margin_deg": pm,
            "ms": float(sensitivity.max()), "max_ks": float((np.abs(c(np.exp(1j * w * ts))) * sensitivity).max()),
            "stable": bool(np.all(np.abs(closed_poles) < 1.0))}


def test_robust_tuning_on_a_dask_scheduler_with_two_workers(design_fmus, dask_cluster):
    robust = ("plant.a0=pct:20", "plant.b0=pct:20")
    result = design("ch3_2", "pi-aw", Targets(overshoot_pct=0.5), fmu_dir=design_fmus, tune=True, bench=False,
                    robust=robust, samples=4, scheduler=dask_cluster, max_evaluations=6, seed=1, validate=200,
                    best_effort=True)  # 6 evaluations: the validation's pass-rate bounds are reported, not required
    t = result.tuning
    # the 4 drawn plants and the 4 corners of the box
    assert t["plants"] == 8 and t["robust"]["statistic"] == "worst case"
    # at seed 1 the worst of the 4 plants meets every constraint at the returned point
    assert t["feasible"]
    after, bounds = t["figures_after"], t["constraints"]
    assert after["overshoot_pct"] <= 0.5 and after["ms"] <= 2.0 and after["max_ks"] <= bounds["max_ks"]
    # the untuned gains overshoot on the worst of these plants: the tuner trades ITAE for feasibility
    assert t["figures_before"]["overshoot_pct"] > 0.5, t["figures_before"]
    rates = t["robust"]["pass_rates"]
    assert set(rates) == {"stable", "overshoot_pct", "ms", "max_ks"}
    assert rates["stable"] == 1.0 and all(0.0 <= v <= 1.0 for v in rates.values())
    assert t["robust"]["validation_seed"] == 2  # a fresh draw, not the tuning plants
    # the margins, again, by python-control from the plant's transfer function and the tuned gains
    kp, ki = result.design.params["Kp"], result.design.params["Ki"]
    nominal = sampled_pi_loop_margins({}, kp, ki)
    reported = result.verification.margins
    assert nominal["stable"] and reported.stable
    assert nominal["gain_margin_db"] == pytest.approx(reported.gain_margin_db, rel=1e-6)
    assert nominal["phase_margin_deg"] == pytest.approx(reported.phase_margin_deg, rel=1e-6)
    assert nominal["ms"] == pytest.approx(reported.ms, rel=1e-3)  # grids differ: 20000 log points here
    assert nominal["max_ks"] == pytest.approx(reported.max_ks, rel=1e-3)
    training = draw_plants(result.design, robust, 4, seed=1) + box_corners(result.design, robust)
    drawn = [sampled_pi_loop_margins(plant, kp, ki) for plant in training]
    assert all(m["stable"] for m in drawn)
    assert max(m["ms"] for m in drawn) == pytest.approx(after["ms"], rel=1e-3)
    assert max(m["ms"] for m in drawn) <= 2.0 * 1.001
    assert max(m["max_ks"] for m in drawn) <= bounds["max_ks"] * 1.001
