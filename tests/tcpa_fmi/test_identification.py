"""Identification: fit ratio, record validation, N4SID round trips and the preset writer (SPEC ch2_ident)."""

import math

import numpy as np
import pytest

from tcpa_fmi.identification.data import (DEFAULT_COLUMNS, IdentificationDataError, _plain_numbers,
                                          _read_row_by_row, from_arrays, read_pulse_response)
from tcpa_fmi.identification.fit import fit_ratio, simulate
from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.identification.n4sid import (METHOD_N4SID, METHOD_N4SID_REFINED, NoZohEquivalentError, d2c_zoh,
                                           identify)
from tcpa_fmi.identification.preset_file import write_plant_preset
from tcpa_fmi.identification.srivc import srivc
from tcpa_fmi.models.hammerstein import HammersteinParams, discretize
from tcpa_fmi.presets import load_preset, preset_sources

PLANT_KEYS = ("order", "a0", "a1", "a2", "b0", "b1", "b2", "y0")
DT = 0.001


def preset_params(name):
    values = load_preset(name, "plant")
    return HammersteinParams(**{k: values[k] for k in PLANT_KEYS})


def multilevel_pulses(duration, hold_min, hold_max, levels, seed):
    """Voltage pulses [V]: random levels held 10 ms-aligned random times, after 1 s at rest."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration / DT))) * DT
    v = np.zeros_like(t)
    k = 1000
    while k < t.size:
        hold = int(rng.uniform(hold_min, hold_max) / 0.01) * 10
        v[k : k + hold] = rng.choice(levels)
        k += hold
    return t, v


def noisy_record(params, t, v, sigma, seed):
    y = simulate(params, t, v) + np.random.default_rng(seed).normal(0.0, sigma, t.size)
    return from_arrays(t, v, y, source="synthetic")


def matched_pole_errors(identified, true):
    est = list(np.roots(identified.denominator))
    errors = []
    for p in np.roots(true.denominator):
        k = int(np.argmin([abs(q - p) for q in est]))
        errors.append(abs(est.pop(k) - p) / abs(p))
    return errors


# --- fit ratio and simulation -------------------------------------------------

def test_fit_ratio_definition():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    assert fit_ratio(y, y) == 100.0
    assert fit_ratio(y, np.full(4, y.mean())) == pytest.approx(0.0)
    assert fit_ratio(y, y + 0.5) == pytest.approx(100 * (1 - 1.0 / math.sqrt(5.0)))
    with pytest.raises(ValueError):
        fit_ratio(np.ones(3), np.ones(3))


@pytest.mark.parametrize("name", ["ch3_2", "ch3_3_standing", "ch3_4"])
def test_simulate_matches_stepping_the_zoh_model(name):
    params = preset_params(name)
    t = np.arange(3000) * DT
    v = np.where(t > 0.5, 5.0, 0.0) + np.sin(7.0 * t)
    system = discretize(params, DT)
    x, ref = system.zero_state(), []
    for vk in v:
        ref.append(system.output(x))
        x = system.step(x, vk * vk)
    assert np.max(np.abs(simulate(params, t, v) - ref)) < 1e-9


def test_first_order_step_is_exponential():
    params = preset_params("ch3_3_standing")
    t = np.arange(20001) * DT
    y = simulate(params, t, np.full(t.size, 3.0))
    assert np.allclose(y, 9.0 * params.dc_gain * (1 - np.exp(-params.a0 * t)), atol=1e-10)


# --- identification round trips -----------------------------------------------

def test_third_order_round_trip_ch3_2():
    true = preset_params("ch3_2")
    t, v = multilevel_pulses(200.0, 0.1, 1.0, [0, 2, 4, 6, 8, 10], seed=0)
    result = identify(noisy_record(true, t, v, 0.01, seed=10), 3, numerator_degree=0)
    errors = matched_pole_errors(result.params, true)
    # measured relative errors: mechanical pair -46.06 +/- 10.62j 6.4e-3, thermal pole -0.3745 3.6e-6, DC gain
    # 4.2e-6, fit 99.28 %; bounds at <= 3x
    assert np.abs(np.roots(true.denominator)[-1]) < 1.0  # np.roots order: the pair, then the thermal pole
    assert errors[0] <= 0.019 and errors[1] <= 0.019 and errors[2] <= 1e-5, (np.roots(result.params.denominator),
                                                                              errors)
    assert result.params.dc_gain == pytest.approx(true.dc_gain, rel=1.2e-5)
    assert result.fit_pct >= 99.0
    assert result.params.b1 == 0.0 and result.params.b2 == 0.0
    assert result.method == METHOD_N4SID_REFINED and result.n4sid_problem is None


def test_third_order_plain_n4sid_is_exact_without_noise():
    true = preset_params("ch3_2")
    t, v = multilevel_pulses(100.0, 1.0, 8.0, [0, 2, 4, 6, 8], seed=1)
    result = identify(noisy_record(true, t, v, 0.0, seed=0), 3, refine_output_error=False)
    assert max(matched_pole_errors(result.n4sid_params, true)) < 1e-4
    assert result.fit_pct > 99.99
    assert result.method == METHOD_N4SID


def test_first_order_round_trip_ch3_3_standing():
    true = preset_params("ch3_3_standing")
    t, v = multilevel_pulses(300.0, 5.0, 40.0, [0, 2, 4, 6, 8], seed=2)
    result = identify(noisy_record(true, t, v, 0.01, seed=11), 1)
    # measured relative errors: a0 3.4e-7, DC gain 3.8e-7, the N4SID estimate's a0 4.3e-5; fit 99.93 %; bounds <= 3x
    assert result.params.a0 == pytest.approx(true.a0, rel=1e-6)
    assert result.params.dc_gain == pytest.approx(true.dc_gain, rel=1.1e-6)
    assert result.fit_pct >= 99.9
    # the subspace estimate alone is already close for the dominant thermal pole
    assert result.n4sid_params.a0 == pytest.approx(true.a0, rel=1.3e-4)


def test_decimation_keyword_sets_the_n4sid_sample_time():
    true = preset_params("ch3_3_standing")
    t, v = multilevel_pulses(120.0, 5.0, 30.0, [0, 2, 4, 6, 8], seed=3)
    result = identify(noisy_record(true, t, v, 0.0, seed=0), 1, decimation=4, refine_output_error=False)
    assert result.decimation == 4 and result.discrete.dt == pytest.approx(0.004)
    assert result.params.a0 == pytest.approx(true.a0, rel=1e-4)
    with pytest.raises(ValueError, match=r"^decimation = 0 must be an integer >= 1$"):
        identify(noisy_record(true, t, v, 0.0, seed=0), 1, decimation=0)


# --- SRIVC (direct continuous-time estimate) ---------------------------------------

@pytest.mark.parametrize(
    "name, start",
    [("ch3_3_standing", [-5.0]), ("ch3_2", [-1.0, -1.0, -1.0]), ("ch3_4", [-0.5, -20.0, -200.0])],
    ids=["first-order", "third-order-from-a-triple-pole", "third-order-real-poles"],
)
def test_srivc_recovers_a_noise_free_plant_from_a_distant_start(name, start):
    true = preset_params(name)
    t, v = multilevel_pulses(100.0, 0.1, 8.0, [0, 2, 4, 6, 8, 10], seed=4)
    y = simulate(true, t, v)
    result = srivc(v * v, y, DT, start, numerator_degree=0)
    assert result.converged
    assert max(matched_pole_errors(result.params, true)) < 1e-3
    assert result.params.dc_gain == pytest.approx(true.dc_gain, rel=1e-4)


def test_srivc_with_all_numerator_coefficients_finds_a_zero():
    true = HammersteinParams(order=2, a0=5.0, a1=30.0, b0=1.0, b1=0.4)  # zero at -2.5 1/s
    t, v = multilevel_pulses(60.0, 0.1, 4.0, [0, 3, 6, 9], seed=5)
    result = srivc(v * v, simulate(true, t, v), DT, [-1.0, -10.0])
    assert result.params.b1 == pytest.approx(0.4, rel=1e-3)
    assert result.params.a0 == pytest.approx(5.0, rel=1e-3)


def test_no_zoh_equivalent_message_uses_plain_numbers():
    a = np.diag([0.9975, 0.8107, -0.8339])
    with pytest.raises(NoZohEquivalentError) as info:
        d2c_zoh(a, np.ones((3, 1)), 0.01)
    assert str(info.value).startswith("discrete pole(s) 0.9975, 0.8107, -0.8339 at dt = 0.01 s:")


# --- record validation -------------------------------------------------------------

def write_csv(path, header, rows):
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


def good_rows(n=50):
    return [f"{k * DT:.3f},{2.0 if k > 10 else 0.0},{0.01 * k}" for k in range(n)]


def test_reads_good_file(tmp_path):
    data = read_pulse_response(write_csv(tmp_path / "ok.csv", "time,v,y", good_rows()))
    assert len(data) == 50 and data.dt == pytest.approx(DT) and data.v[20] == 2.0


def test_reads_fmpy_csv_with_column_mapping(tmp_path):
    path = write_csv(tmp_path / "fmpy.csv", '"time","plant.v","plant.y","r"', [r + ",0" for r in good_rows()])
    data = read_pulse_response(path, columns={"v": "plant.v", "y": "plant.y"})
    assert data.y[5] == pytest.approx(0.05)


@pytest.mark.parametrize(
    "header, rows, match",
    [
        ("time,volt,y", good_rows(), r"bad\.csv: line 1 \(header\): missing column 'v'"),
        ("time,v", [r.rsplit(",", 1)[0] for r in good_rows()], r"missing column 'y'"),
        ("time,v,y", good_rows()[:5] + ["0.005,1.0,nan"] + good_rows()[6:], r"line 7, column 'y': 'nan'"),
        ("time,v,y", good_rows()[:5] + ["0.005,,0.1"] + good_rows()[6:], r"line 7, column 'v': empty"),
        ("time,v,y", good_rows()[:5] + ["0.005,abc,0.1"] + good_rows()[6:], r"line 7, column 'v': 'abc'"),
        ("time,v,y", good_rows()[:5] + ["0.005,1.0"] + good_rows()[6:], r"line 7: 2 fields"),
        ("time,v,y", good_rows()[:5] + ["0.003,1.0,0.1"] + good_rows()[6:], r"line 7, column 'time'.*does not increase"),
        ("time,v,y", good_rows()[:30] + ["0.0305,1.0,0.1"] + good_rows()[31:], r"line 32, column 'time'.*uniform"),
        ("time,v,y", [f"{k * DT:.3f},3.0,0.0" for k in range(50)], r"column 'v' is constant"),
        ("time,v,y", [], r"only 0 data rows"),
    ],
    ids=["misnamed-v", "missing-y", "nan", "empty-field", "not-a-number", "short-row",
         "non-monotonic", "non-uniform", "constant-input", "no-rows"],
)
def test_bad_files_name_file_and_row_or_column(tmp_path, header, rows, match):
    with pytest.raises(IdentificationDataError, match=match):
        read_pulse_response(write_csv(tmp_path / "bad.csv", header, rows))


def test_a_file_of_plain_numbers_reads_as_the_row_by_row_reader_reads_it(tmp_path):
    rows = [f"{k * DT!r},{2.0 * math.sin(k / 7.0)!r},{math.exp(-k / 13.0) / 3.0!r}, {k}" for k in range(200)]
    path = write_csv(tmp_path / "plain.csv", '"time","v","y","k"', rows)
    assert _plain_numbers(path, 4) is not None  # the NumPy path
    data = read_pulse_response(path)
    by_rows = _read_row_by_row(path, str(path), ["time", "v", "y", "k"], {"time": 0, "v": 1, "y": 2},
                               DEFAULT_COLUMNS)
    for name in ("time", "v", "y"):
        assert np.array_equal(getattr(data, name), getattr(by_rows, name))


def test_a_time_that_does_not_increase_after_blank_lines_is_named_by_its_line_in_the_file(tmp_path):
    rows = good_rows()[:3] + ["", ""] + good_rows()[3:5] + ["0.003,1.0,0.1"] + good_rows()[6:]
    with pytest.raises(IdentificationDataError, match=r"line 9, column 'time'.*does not increase"):
        read_pulse_response(write_csv(tmp_path / "bad.csv", "time,v,y", rows))


def test_missing_file_and_unknown_role(tmp_path):
    with pytest.raises(IdentificationDataError, match="nope.csv: cannot read"):
        read_pulse_response(tmp_path / "nope.csv")
    with pytest.raises(IdentificationDataError, match="unknown column role"):
        read_pulse_response(tmp_path / "nope.csv", columns={"u": "x"})


@pytest.mark.parametrize(
    "time, v, message",
    [
        ([0.0, 0.001, 0.002, 0.001, 0.004], [0, 1, 1, 1, 1], "index 3, column 'time': time 0.001 does not increase "
                                                             "(previous 0.002)"),
        ([0.0, 1.0, 2.0, 2.5, 4.0], [0, 1, 1, 1, 1], "time step 0.5 s differs from the mean step 1 s"),
        ([0.0, 1.0, 2.0], [3.0, 3.0, 3.0], "column 'v' is constant (3.0 V)"),
        ([0.0, 1.0, np.inf], [0, 1, 1], "index 2, column 'time': value inf is not a finite number"),
    ],
    ids=["non-monotonic", "non-uniform", "constant-input", "infinite"],
)
def test_record_errors_show_plain_numbers(time, v, message):
    time = np.asarray(time, dtype=float)
    with pytest.raises(IdentificationDataError) as info:
        from_arrays(time, np.asarray(v, dtype=float), np.zeros(time.size), source="rec")
    assert message in str(info.value) and "np." not in str(info.value)


def test_too_few_samples_for_the_order():
    t = np.arange(2000) * DT
    data = from_arrays(t, np.where(t > 0.5, 2.0, 0.0), np.zeros_like(t), source="short.csv")
    with pytest.raises(IdentificationDataError, match=r"short.csv: 2000 samples are too few for order 3"):
        identify(data, 3)


def test_array_nan_names_index_and_column():
    t = np.arange(10) * DT
    y = np.zeros(10)
    y[4] = np.nan
    with pytest.raises(IdentificationDataError, match=r"rec: index 4, column 'y'"):
        from_arrays(t, np.arange(10.0), y, source="rec")


# --- preset writer --------------------------------------------------------------------

def test_preset_round_trip(tmp_path):
    params = HammersteinParams(order=2, a0=2.5, a1=3.25, a2=0.0, b0=1.0 / 3.0, b1=-0.125, b2=0.0)
    path = write_plant_preset(tmp_path / "ident.toml", params, 93.456, 'runs/pulse "1".csv')
    values = load_preset(path, "plant")
    assert HammersteinParams(**{k: values[k] for k in PLANT_KEYS}) == params
    assert values["fit_pct"] == 93.456 and values["data"] == 'runs/pulse "1".csv'
    assert values["method"] == "N4SID + ZOH d2c"
    assert [p.name for p in tmp_path.iterdir()] == ["ident.toml"]  # no temporary left behind


def test_preset_write_is_atomic_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "ident.toml"
    target.write_text("old = 1\n", encoding="utf-8")

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr("tcpa_fmi.files.os.replace", fail)
    with pytest.raises(OSError):
        write_plant_preset(target, preset_params("ch3_3_standing"), 90.0, "x.csv")
    assert target.read_text(encoding="utf-8") == "old = 1\n"
    assert [p.name for p in tmp_path.iterdir()] == ["ident.toml"]


def test_preset_records_the_method_and_why(tmp_path):
    path = write_plant_preset(tmp_path / "ident.toml", preset_params("ch3_2"), 91.0, "bench.csv",
                              method="SRIVC + output-error refinement", method_note="N4SID: no ZOH equivalent")
    assert load_preset(path, "plant")["method"] == "SRIVC + output-error refinement"
    assert preset_sources(path, "plant")["method"] == "N4SID: no ZOH equivalent"


# --- command line ---------------------------------------------------------------------

def test_identify_command_takes_the_decimation(tmp_path, capsys):
    true = preset_params("ch3_3_standing")
    t, v = multilevel_pulses(120.0, 5.0, 30.0, [0, 2, 4, 6, 8], seed=3)
    data = noisy_record(true, t, v, 0.001, seed=6)
    csv = tmp_path / "bench.csv"
    np.savetxt(csv, np.column_stack([data.time, data.v, data.y]), delimiter=",", header="time,v,y",
               comments="", fmt=("%.3f", "%.6g", "%.9g"))
    assert main(["identify", str(csv), "--order", "1", "--decimate", "5"]) == 0
    out = capsys.readouterr().out
    assert f"method {METHOD_N4SID_REFINED} (N4SID decimation 5)" in out and "not used" not in out
    assert load_preset(tmp_path / "bench.preset.toml", "plant")["method"] == METHOD_N4SID_REFINED


@pytest.mark.parametrize("value", ["0", "-3", "two"])
def test_identify_command_rejects_a_bad_decimation(tmp_path, capsys, value):
    with pytest.raises(SystemExit) as info:
        main(["identify", str(tmp_path / "bench.csv"), "--order", "1", "--decimate", value])
    assert info.value.code == 2
    assert "--decimate" in capsys.readouterr().err
