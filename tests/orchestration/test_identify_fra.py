"""Identification end to end: data from the bench FMU, `tcpa-fmi identify`, presets into FMUs, FRA."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from fmpy.util import read_csv

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.fra import run_fra_scenario
from tcpa_fmi.orchestration.runner import run_scenario
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.fmu.build import build_fmu
from tcpa_fmi.identification.fit import simulate
from tcpa_fmi.models.hammerstein import HammersteinParams
from tcpa_fmi.presets import load_preset
from tests.conftest import REPO
from tests.fmus.fmu_stepper import FmuStepper


@pytest.fixture(scope="module")
def ident_csv(fmu_dir, tmp_path_factory):
    """The ch2_ident scenario's record (Reference multistep -> TcpaLabPlant), co-simulated at 1 ms."""
    out = tmp_path_factory.mktemp("ident")
    run = run_scenario(load_scenario("ch2_ident"), fmu_dir, out, figures=False)
    return run.out_dir / f"{run.entries[0]['case']}.csv"


@pytest.fixture(scope="module")
def identified(ident_csv, tmp_path_factory):
    out = tmp_path_factory.mktemp("identified")
    code = main(["identify", str(ident_csv), "--order", "1", "--out", str(out / "mine.toml"),
                 "--plot", str(out / "mine.png"), "--column", "v=reference.r", "--column", "y=plant.y"])
    assert code == 0
    return out


def test_identify_on_the_bench_gives_a_thesis_like_fit(identified):
    values = load_preset(identified / "mine.toml", "plant")
    assert values["order"] == 1
    assert 80.0 < values["fit_pct"] < 97.0, values["fit_pct"]
    # the bench linearises near ch3_3_standing: the identified pole lies near 0.1399 1/s
    assert values["a0"] == pytest.approx(0.1399, rel=0.15)
    assert (identified / "mine.png").stat().st_size > 0


def test_a_preset_written_by_identify_builds_fmus_that_match_the_identified_model(identified, tmp_path):
    values = load_preset(identified / "mine.toml", "plant")
    params = HammersteinParams(**{k: values[k] for k in ("order", "a0", "a1", "a2", "b0", "b1", "b2")})
    fmu = build_fmu(REPO / "fmus" / "TcpaPlant", tmp_path, preset=identified / "mine.toml")
    plant = FmuStepper(fmu)
    t = np.arange(3001) * 0.001
    v = np.where(t < 1.5, 4.0, 2.0)
    y = []
    for vk in v:
        y.append(plant.get("y")[0])
        plant.set({"v": float(vk)})
        plant.step()
    plant.close()
    np.testing.assert_allclose(y, simulate(params, t, v), rtol=1e-9, atol=1e-12)


def test_run_accepts_an_identified_preset(identified, fmu_dir, tmp_path):
    """The plant of the run is the identified G(s): its y is scipy's ZOH response of b0 / (s + a0) to the
    recorded v^2 until the event at 45 s changes a0 and b0 (measured 7.9e-13 of the range, bound 1e-10), and
    not the response of the scenario's own plant."""
    from scipy import signal

    code = main(["run", "ch3_3_dob", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path),
                 "--preset", f"plant={identified / 'mine.toml'}"])
    assert code == 0
    entries = json.loads((tmp_path / "ch3_3_dob" / "metrics.json").read_text())
    assert len(entries) == 8
    values = load_preset(identified / "mine.toml", "plant")
    run = read_csv(str(tmp_path / "ch3_3_dob" / f"{entries[0]['case']}.csv"))
    before = run["time"] < 45.0
    t, v, y = run["time"][before], run["controller.v"][before], run["plant.y"][before]
    _, expected, _ = signal.lsim(([values["b0"]], [1.0, values["a0"]]), v * v, t, interp=False)
    span = float(np.ptp(expected))
    assert span > 0.5
    assert np.max(np.abs(y - expected)) <= 1e-10 * span
    nominal = load_preset("ch3_3_standing", "plant")  # the scenario's own plant, which the preset replaced
    _, other, _ = signal.lsim(([nominal["b0"]], [1.0, nominal["a0"]]), v * v, t, interp=False)
    assert np.max(np.abs(y - other)) > 1e-3 * span  # measured 3.9e-2 of the range


@pytest.mark.parametrize("problem", ["missing-column", "nan", "non-monotonic-time"])
def test_identify_bad_input_exits_2_names_the_problem_and_writes_nothing(problem, tmp_path, capsys):
    t = np.arange(2000) * 0.001
    v = np.where(t < 1.0, 3.0, 0.0)
    y = 0.1 * v
    rows = ["time,v,y"] + [f"{a:.3f},{b:.6g},{c:.6g}" for a, b, c in zip(t, v, y)]
    if problem == "missing-column":
        rows = ["time,volts,y"] + rows[1:]
    elif problem == "nan":
        rows[101] = "0.1,nan,0.3"
    else:
        rows[51], rows[52] = rows[52], rows[51]
    data = tmp_path / "bench.csv"
    data.write_text("\n".join(rows) + "\n")
    code = main(["identify", str(data), "--order", "1"])
    err = capsys.readouterr().err
    assert code == 2
    assert "bench.csv" in err
    expected = {"missing-column": r"\bv\b", "nan": r"line 102|row", "non-monotonic-time": r"time"}[problem]
    assert re.search(expected, err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bench.csv"]


def test_fra_on_the_bench_reproduces_the_thesis_properties(native_fmu_dir, tmp_path):
    """A reduced ch2_fra (5 frequencies, 3 conditions) through the same parallel runner, on the native FMUs."""
    text = (REPO / "orchestration" / "scenarios" / "ch2_fra.toml").read_text()
    text = text.replace("f_min = 0.01", "f_min = 0.05").replace("n = 21", "n = 5")
    text = re.sub(r"conditions = \[.*\]", "conditions = [[1.0, 2.0], [1.0, 1.0], [0.5, 2.0]]", text)
    path = tmp_path / "fra_small.toml"
    path.write_text(text)
    run = run_fra_scenario(load_scenario(path), native_fmu_dir, tmp_path / "out", workers=2)
    failed = [(c.claim.thesis, c.measured) for c in run.claims if not c.agrees]
    assert not failed, failed
    table = np.genfromtxt(run.out_dir / "fra.csv", delimiter=",", names=True)
    assert len(table) == 15
    assert {p.name for p in run.figures} == {"bode_amplitude.png", "bode_offset.png", "normalised.png"}


def test_fra_of_the_linear_plant_measures_2_voff_g(native_fmu_dir, tmp_path):
    """ch2_fra with TcpaPlant (G(s) v^2, preset ch3_3_standing) in place of the bench, co-simulated: each gain is
    2 V_off |G(j 2 pi f)| computed here within 0.005 dB (measured 3.4e-4 dB, the analyser's own error; a 1 %
    gain error is 0.086 dB), each phase arg G(j 2 pi f) within 0.2 deg (measured 0.018 deg)."""
    text = (REPO / "orchestration" / "scenarios" / "ch2_fra.toml").read_text()
    text = text.replace('fmu = "TcpaLabPlant"\npreset = "lab_ch3_3"', 'fmu = "TcpaPlant"\npreset = "ch3_3_standing"')
    text = text.replace("f_min = 0.01", "f_min = 0.05").replace("n = 21", "n = 5")
    text = re.sub(r"conditions = \[.*\]", "conditions = [[1.0, 2.0], [0.5, 1.5]]", text)
    path = tmp_path / "fra_linear.toml"
    path.write_text(text)
    run = run_fra_scenario(load_scenario(path), native_fmu_dir, tmp_path / "out", workers=2)
    table = np.genfromtxt(run.out_dir / "fra.csv", delimiter=",", names=True)
    assert len(table) == 10
    p = load_preset("ch3_3_standing", "plant")
    g = p["b0"] / (2j * np.pi * table["frequency_Hz"] + p["a0"])
    error = np.abs(table["gain_dB"] - 20 * np.log10(2 * table["offset_V"] * np.abs(g)))
    assert np.max(error) <= 0.005
    phase = np.degrees(np.angle(g)) - 180.0 * table["frequency_Hz"] * 0.001  # with the 1 ms hold's half-sample lag
    assert np.max(np.abs(table["phase_deg"] - phase)) <= 0.2
