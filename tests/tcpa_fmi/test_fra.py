"""Frequency response analysis on the nominal first-order plant (SPEC ch2_fra, thesis Figs. 9, 11)."""

import math

import numpy as np
import pytest

from tcpa_fmi.identification.fit import simulate
from tcpa_fmi.identification.fra import analyse, excitation, excitation_frequencies, periods_for
from tcpa_fmi.models.hammerstein import HammersteinParams
from tcpa_fmi.presets import load_preset

PLANT_KEYS = ("order", "a0", "a1", "a2", "b0", "b1", "b2", "y0")
NOISE_SIGMA = 0.005  # [%]: laser displacement meter noise, top of SPEC 1.2's 0.001-0.005 %
FREQUENCIES = excitation_frequencies()


def nominal() -> HammersteinParams:
    values = load_preset("ch3_3_standing", "plant")
    return HammersteinParams(**{k: values[k] for k in PLANT_KEYS})


def sweep(amplitude, offset, seed=0, noise_sigma=NOISE_SIGMA):
    """Run the analyser at all 21 frequencies on the exact ZOH model plus white noise of ``noise_sigma`` [%]."""
    params = nominal()
    rng = np.random.default_rng(seed)
    points = []
    for f in FREQUENCIES:
        settle, measure = periods_for(f)
        t, v = excitation(f, amplitude, offset, settle, measure)
        y = simulate(params, t, v) + rng.normal(0.0, noise_sigma, t.size)
        points.append(analyse(t, v, y, f, amplitude, offset, settle, measure))
    return points


def g_jw(f):
    """G(j 2 pi f) = b0 / (j 2 pi f + a0) of the preset, computed here [%/V^2]."""
    p = load_preset("ch3_3_standing", "plant")
    return p["b0"] / (2j * math.pi * f + p["a0"])


def expected_phase_deg(f):
    """arg G(j 2 pi f) plus the half-sample lag of the input's 1 ms hold, -180 f dt [deg]."""
    return math.degrees(np.angle(g_jw(f))) - 180.0 * f * 0.001


def test_frequencies_log_spaced():
    assert len(FREQUENCIES) == 21
    assert FREQUENCIES[0] == pytest.approx(0.01) and FREQUENCIES[-1] == pytest.approx(1.0)
    assert np.allclose(np.diff(np.log10(FREQUENCIES)), 0.1)


def test_periods_settle_eight_time_constants():
    for f in FREQUENCIES:
        settle, measure = periods_for(f)
        assert settle / f >= 8 / 0.1399 and measure >= 3


@pytest.fixture(scope="module")
def sweep_2v_1v():
    return sweep(1.0, 2.0)


def test_noise_free_gain_and_phase_match_2voff_g():
    """Without noise the analyser's own error: measured 4.2e-4 dB and 0.013 deg (its window is a fraction of a
    sample off whole periods); bounds 0.005 dB (12x) and 0.1 deg (8x).  A 1 % gain error is 0.086 dB."""
    for point in sweep(1.0, 2.0, noise_sigma=0.0):
        assert point.gain_db == pytest.approx(20 * math.log10(2 * 2.0 * abs(g_jw(point.frequency))), abs=0.005), point
        assert point.phase_deg == pytest.approx(expected_phase_deg(point.frequency), abs=0.1), point


def test_gain_and_phase_match_2voff_g(sweep_2v_1v):
    """With 0.005 % noise: measured 0.0063 dB and 0.065 deg at most over the 21 frequencies (1.7 times the
    noise's standard deviation of the gain at 1 Hz); bounds 0.02 dB (3x) and 0.2 deg (3x)."""
    for point in sweep_2v_1v:
        assert point.gain_db == pytest.approx(20 * math.log10(2 * 2.0 * abs(g_jw(point.frequency))), abs=0.02), point
        assert point.phase_deg == pytest.approx(expected_phase_deg(point.frequency), abs=0.2), point


def test_slope_minus_20_db_per_decade_above_corner(sweep_2v_1v):
    high = [p for p in sweep_2v_1v if p.frequency >= 0.25]  # corner 0.1399 / 2 pi = 0.022 Hz
    slope = np.polyfit(np.log10([p.frequency for p in high]), [p.gain_db for p in high], 1)[0]
    assert slope == pytest.approx(-20.0, abs=0.5)
    assert sweep_2v_1v[-1].phase_deg == pytest.approx(-90.0, abs=2.0)


@pytest.mark.parametrize("amplitude, offset", [(0.5, 2.0), (1.0, 2.0), (1.0, 2.5)], ids=["A0.5-V2", "A1-V2", "A1-V2.5"])
def test_coherence_near_one_with_noise(amplitude, offset):
    points = sweep(amplitude, offset, seed=1)
    assert min(p.coherence for p in points) >= 0.99


def test_coherence_drops_for_noise_only():
    f = 0.5
    settle, measure = periods_for(f)
    t, v = excitation(f, 1.0, 2.0, settle, measure)
    y = np.random.default_rng(2).normal(0.0, 1.0, t.size)
    assert analyse(t, v, y, f, 1.0, 2.0, settle, measure).coherence < 0.5


def test_gain_grows_with_offset_and_normalised_curves_overlap():
    offsets = (1.0, 1.5, 2.0, 2.5)
    sweeps = [sweep(1.0, off, seed=3) for off in offsets]
    for k in range(len(FREQUENCIES)):
        gains = [s[k].gain for s in sweeps]
        assert all(a < b for a, b in zip(gains, gains[1:]))
        normalised = [s[k].normalised_gain_db for s in sweeps]
        # measured: spread 0.012 dB, distance to |G| 0.020 dB at most (at V_off = 1 V, where the first
        # harmonic 2 V_off A |G| is smallest against the noise); bounds 0.05 dB (4x and 2.5x)
        assert max(normalised) - min(normalised) <= 0.05
        for value in normalised:
            assert value == pytest.approx(20 * math.log10(abs(g_jw(FREQUENCIES[k]))), abs=0.05)


def test_amplitude_series_overlap():
    sweeps = [sweep(a, 2.0, seed=4) for a in (0.5, 1.0, 1.5, 2.0)]
    for k in range(len(FREQUENCIES)):
        gains = [s[k].gain_db for s in sweeps]
        assert max(gains) - min(gains) <= 0.05  # measured 0.016 dB (3x)


def test_rejects_wrong_amplitude_and_short_record():
    t, v = excitation(0.1, 1.0, 2.0, 1, 3)
    with pytest.raises(ValueError, match="amplitude"):
        analyse(t, v, v, 0.1, 2.0, 2.0, 1, 3)
    with pytest.raises(ValueError, match="too short"):
        analyse(t, v, v, 0.1, 1.0, 2.0, 2, 3)
