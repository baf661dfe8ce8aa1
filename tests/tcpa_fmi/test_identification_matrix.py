"""Identification at the true order on a seeded matrix of synthetic pulse-response records.

The plants are TCPA-like but not thesis presets: a slow thermal pole 0.1-0.5 1/s
times fast real poles or a complex mechanical pair at 10-100 1/s, DC gain
0.05-0.12 %/V^2, driven by multilevel voltage pulses through u = v^2
(the Hammerstein model y = G(s)[v^2]), 60-200 s at 1 kHz, white noise of
0-0.05 % of the output range.  The records are generated with
:func:`scipy.signal.lsim` (ZOH input), independently of
:mod:`tcpa_fmi.identification.fit`.  Each case is identified at its true order
as ``tcpa-fmi identify`` does it (numerator b0 only unless stated).

Bounds per case (:data:`BOUNDS`): each relative error at most 3x the error measured on this matrix
(rounded down), capped at 5 %, for the DC gain and for every pole, each true pole matched to the nearest
identified one.  A pole k times faster than the thermal one has a mode k times smaller in the response, so
the noise moves it k times more: in ``o3-p0.1-c80+20j-200s-n0.02`` the 80 +/- 20j pair, 800 times faster than
the 0.1 1/s thermal pole, comes out 14 % off (measured), so no 5 % bound holds for it; what that record
identifies is its DC gain and its dominant (thermal) pole, and the fit, which are asserted (its pair is not).
Fit ratio: at least the true model's on the same record minus 1e-6 percentage points (measured: the
identified model fits every record at least as well as the true one, by up to 8e-6 points: it fits the noise).

The last case is the record that made N4SID give up before SRIVC existed:
thermal pole 0.25 1/s, mechanical pair -25 +/- 10j 1/s, 0.01 % sensor noise
(in % strain, about 0.1 % of the output range), 160 s, order 3: N4SID's
discrete poles at 10 ms are 0.9975, 0.8239, -0.8285, the last on the negative
real axis, so there is no ZOH equivalent and the identification must take the
SRIVC path.  It is also run through the ``tcpa-fmi identify`` command line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy import signal

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.identification.data import PulseResponse, from_arrays
from tcpa_fmi.identification.fit import model_fit
from tcpa_fmi.identification.n4sid import METHOD_SRIVC_REFINED, identify
from tcpa_fmi.models.hammerstein import HammersteinParams
from tcpa_fmi.presets import load_preset
from tests.tcpa_fmi.test_identification import matched_pole_errors

DT = 0.001
LEVELS = (0.0, 2.0, 4.0, 5.0, 6.0, 8.0, 10.0)


@dataclass(frozen=True)
class Case:
    """A synthetic plant and record.

    Attributes
    ----------
    slow : float
        Thermal pole magnitude [1/s] (the pole is at -slow).
    fast : tuple
        Fast poles, magnitudes [1/s]: a real number r is a pole at -r, a complex
        number c a pair at -c and -conj(c).
    gain : float
        DC gain G(0) [%/V^2].
    duration : float
        Record length [s].
    noise : float
        Standard deviation of the measurement noise [% of the output range].
    seed : int
        Seed of the pulse levels and durations and of the noise.
    sensor_noise : float
        Further noise standard deviation [% strain, the unit of y].
    numerator_degree : int or None
        Numerator degree the identification estimates (None: all n coefficients).
    no_zoh_equivalent : bool
        N4SID's discrete model has a pole on the negative real axis, so the
        identification must take the SRIVC path.
    """

    slow: float
    fast: tuple = ()
    gain: float = 0.1
    duration: float = 120.0
    noise: float = 0.0
    seed: int = 0
    sensor_noise: float = 0.0
    numerator_degree: int | None = 0
    no_zoh_equivalent: bool = False

    @property
    def plant(self) -> HammersteinParams:
        """The true G(s) = b0 / A(s)."""
        poles = [-self.slow]
        for p in self.fast:
            p = complex(p)
            poles += [-p, -p.conjugate()] if p.imag else [-p.real]
        den = np.real(np.poly(poles))
        n = len(poles)
        a = [float(c) for c in den[::-1][:n]] + [0.0] * (3 - n)
        return HammersteinParams(order=n, a0=a[0], a1=a[1], a2=a[2], b0=float(self.gain * den[-1]))


CASES = {
    "o1-p0.1-60s-clean": Case(0.1, gain=0.08, duration=60.0, seed=1),
    "o1-p0.5-100s-n0.05": Case(0.5, gain=0.05, duration=100.0, noise=0.05, seed=2),
    "o1-p0.3-200s-n0.02": Case(0.3, gain=0.12, duration=200.0, noise=0.02, seed=3),
    "o2-p0.2-r20-120s-n0.01": Case(0.2, (20.0,), duration=120.0, noise=0.01, seed=4),
    "o2-p0.4-r90-80s-n0.05": Case(0.4, (90.0,), gain=0.07, duration=80.0, noise=0.05, seed=5),
    "o2-p0.1-r50-200s-clean-all-zeros": Case(0.1, (50.0,), duration=200.0, seed=6, numerator_degree=None),
    "o3-p0.15-r12-r60-150s-n0.03": Case(0.15, (12.0, 60.0), gain=0.09, duration=150.0, noise=0.03, seed=7),
    "o3-p0.5-c30+30j-60s-n0.05": Case(0.5, (30 + 30j,), gain=0.06, duration=60.0, noise=0.05, seed=8),
    "o3-p0.1-c80+20j-200s-n0.02": Case(0.1, (80 + 20j,), gain=0.11, duration=200.0, noise=0.02, seed=9),
    "o3-p0.35-c15+10j-100s-clean": Case(0.35, (15 + 10j,), duration=100.0, seed=10),
    "o3-p0.25-r40-r100-90s-n0.05": Case(0.25, (40.0, 100.0), gain=0.08, duration=90.0, noise=0.05, seed=11),
    "o3-p0.2-c50+45j-120s-n0.01-all-zeros": Case(0.2, (50 + 45j,), duration=120.0, noise=0.01, seed=12,
                                                 numerator_degree=None),
    "o3-p0.25-c25+10j-160s-sensor0.01-no-zoh-equivalent": Case(0.25, (25 + 10j,), duration=160.0, seed=8,
                                                               sensor_noise=0.01, no_zoh_equivalent=True),
}
NO_ZOH_CASE = "o3-p0.25-c25+10j-160s-sensor0.01-no-zoh-equivalent"


def multilevel_pulses(duration: float, slow: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Voltage [V] after 1 s at rest: random levels held 0.1 s to min(2 / slow, duration / 8)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration / DT))) * DT
    v = np.zeros_like(t)
    k = int(round(1.0 / DT))
    longest = min(2.0 / slow, duration / 8.0)
    while k < t.size:
        hold = int(rng.uniform(0.1, longest) / DT)
        v[k : k + hold] = rng.choice(LEVELS)
        k += hold
    return t, v


def synthetic_record(case: Case) -> tuple[PulseResponse, float]:
    """Noisy response of ``case.plant`` to pulses, y = G(s)[v^2] with v held over each step, and the
    noise's standard deviation as a fraction of the noise-free output's range."""
    plant = case.plant
    t, v = multilevel_pulses(case.duration, case.slow, case.seed)
    numerator = np.trim_zeros(np.array(plant.numerator), "f")
    _, y, _ = signal.lsim((numerator, list(plant.denominator)), v * v, t, interp=False)
    sigma = case.noise / 100.0 * np.ptp(y) + case.sensor_noise
    y_noisy = y + np.random.default_rng(case.seed + 1000).normal(0.0, sigma, t.size)
    return from_arrays(t, v, y_noisy, source=f"synthetic seed {case.seed}"), float(sigma / np.ptp(y))


BOUNDS = {  # case -> (DC gain, poles in np.roots order of the true denominator); None: not identifiable to 5 %
    "o1-p0.1-60s-clean": (6.4e-13, (6.4e-13,)),  # measured 2.1e-13; 2.1e-13
    "o1-p0.5-100s-n0.05": (9.3e-06, (5.6e-05,)),  # measured 3.1e-06; 1.9e-05
    "o1-p0.3-200s-n0.02": (4.1e-07, (1e-05,)),  # measured 1.4e-07; 3.5e-06
    "o2-p0.2-r20-120s-n0.01": (1.1e-06, (0.00076, 9e-06)),  # measured 3.7e-07; 0.00025, 3e-06
    "o2-p0.4-r90-80s-n0.05": (6.4e-06, (0.001, 6.3e-05)),  # measured 2.2e-06; 0.00037, 2.1e-05
    "o2-p0.1-r50-200s-clean-all-zeros": (1.8e-12, (4.4e-09, 1.4e-12)),  # measured 6e-13; 1.5e-09, 4.7e-13
    "o3-p0.15-r12-r60-150s-n0.03": (1.1e-07, (0.013, 0.0031, 5.4e-06)),  # measured 3.8e-08; 0.0044, 0.0011, 1.8e-06
    "o3-p0.5-c30+30j-60s-n0.05": (6.2e-06, (0.0068, 0.0068, 1.8e-05)),  # measured 2.1e-06; 0.0023 (pair), 6.1e-06
    # the pair 800x faster than the thermal pole: 14 % off (measured), not identifiable to 5 % from this record
    "o3-p0.1-c80+20j-200s-n0.02": (2.1e-06, (None, None, 7.3e-06)),  # measured 7.3e-07; 0.14 (pair), 2.4e-06
    "o3-p0.35-c15+10j-100s-clean": (6.1e-13, (8.4e-12, 8.4e-12, 7.3e-13)),  # measured 2e-13; 2.8e-12 (pair), 2.5e-13
    "o3-p0.25-r40-r100-90s-n0.05": (9.1e-06, (0.05, 0.05, 1.8e-05)),  # measured 3.1e-06; 0.038, 0.017, 6.1e-06
    "o3-p0.2-c50+45j-120s-n0.01-all-zeros": (7.7e-08, (0.032, 0.032, 3.6e-07)),  # measured 2.6e-08; 0.011, 1.2e-07
    # measured 2.9e-06; 0.0056 (pair), 8.2e-07
    "o3-p0.25-c25+10j-160s-sensor0.01-no-zoh-equivalent": (8.7e-06, (0.016, 0.016, 2.4e-06)),
}
"""Relative error bounds per case: <= 3x the measured error, at most 5 % (module docstring)."""
FIT_MARGIN = 1e-6
"""The identified model's fit ratio may fall below the true model's by this much [percentage points]."""


def test_bounds_cover_every_case_within_five_percent():
    assert set(BOUNDS) == set(CASES)
    for name, (gain, poles) in BOUNDS.items():
        assert len(poles) == CASES[name].plant.order and gain <= 0.05
        assert all(b is None or b <= 0.05 for b in poles)
        slow = int(np.argmin(np.abs(np.roots(CASES[name].plant.denominator))))
        assert poles[slow] is not None, name  # the dominant pole is always asserted


@pytest.mark.parametrize("name", list(CASES), ids=list(CASES))
def test_identification_at_the_true_order_recovers_gain_every_pole_and_fit(name):
    case = CASES[name]
    true = case.plant
    data, sigma = synthetic_record(case)
    result = identify(data, true.order, numerator_degree=case.numerator_degree)
    true_fit = model_fit(true, data.time, data.v, data.y)
    true_poles = np.roots(true.denominator)
    gain_error = abs(result.params.dc_gain / true.dc_gain - 1.0)
    pole_errors = matched_pole_errors(result.params, true)
    gain_bound, bounds = BOUNDS[name]
    poles = ", ".join(f"{p:.4g}: {e:.2e} (bound {b})" for p, e, b in zip(true_poles, pole_errors, bounds))
    summary = (f"{result.method}; noise {sigma:.1e} of the range; DC gain error {gain_error:.2e} "
               f"(bound {gain_bound:.1e}); pole errors {poles}; fit {result.fit_pct:.6f} % vs true {true_fit:.6f} %")
    assert result.params.order == true.order
    assert gain_error <= gain_bound, summary
    assert all(b is None or e <= b for e, b in zip(pole_errors, bounds)), summary
    assert result.fit_pct >= true_fit - FIT_MARGIN, summary
    if case.no_zoh_equivalent:
        discrete = np.linalg.eigvals(result.discrete.a)
        assert np.any((np.abs(discrete.imag) < 1e-12) & (discrete.real < 0.0)), discrete
        assert result.method == METHOD_SRIVC_REFINED and result.n4sid_params is None
        assert "negative real axis" in result.n4sid_problem and "np." not in result.n4sid_problem


def test_identify_command_reports_the_srivc_path_and_writes_it_to_the_preset(tmp_path, capsys):
    case = CASES[NO_ZOH_CASE]
    data, sigma = synthetic_record(case)
    csv = tmp_path / "bench.csv"
    np.savetxt(csv, np.column_stack([data.time, data.v, data.y]), delimiter=",", header="time,v,y",
               comments="", fmt=("%.3f", "%.6g", "%.9g"))
    code = main(["identify", str(csv), "--order", "3"])
    out = capsys.readouterr().out
    assert code == 0
    assert f"method {METHOD_SRIVC_REFINED} (N4SID decimation 10)" in out
    assert "N4SID model not used: discrete pole(s) 0.9975, " in out and "negative real axis" in out
    assert "np.float64" not in out and "array(" not in out
    values = load_preset(tmp_path / "bench.preset.toml", "plant")
    assert values["method"] == METHOD_SRIVC_REFINED
    assert values["order"] == 3
    identified = HammersteinParams(**{k: values[k] for k in ("order", "a0", "a1", "a2", "b0", "b1", "b2")})
    # through the CSV's 9 digits the same as in process: slow pole measured 8.2e-7 off, pair 5.6e-3
    assert all(e <= b for e, b in zip(matched_pole_errors(identified, case.plant), BOUNDS[NO_ZOH_CASE][1]))
