"""A sweep's metrics in C (orchestration/core/window_metrics.c) equal tcpa_fmi.metrics' bit for bit.

The windows are drawn to reach every branch of the definitions: steps up and down, a constant reference,
responses that overshoot or never reach 90 %, settle or never do, NaNs in the output or the reference,
windows of one sample; y and r are columns of a rows array as the loop writes them (strided).
"""

from __future__ import annotations

import numpy as np
import pytest

from tcpa_fmi.metrics import METRICS, window_metrics
from tcpa_fmi.orchestration.native_loop import load_library
from tcpa_fmi.orchestration.native_loop.window_metrics import KINDS, NativeWindowMetrics

WINDOWS = 3000


def drawn_window(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, y, r) of one random window."""
    n = int(rng.choice([1, 2, 3, 50, 2001, 5000]))
    t = float(rng.choice([0.0, 0.25])) + np.arange(n) * float(rng.choice([1e-3, 1e-4]))
    r = np.full(n, float(rng.choice([0.0, 2.0, -1.0])))
    if n > 1 and rng.random() < 0.8:  # a step (else a constant reference)
        k = int(rng.integers(0, n))
        r[k:] = r[0] + float(rng.choice([6.0, -6.0, 1e-9]))
    else:
        k = 0
    shape = rng.choice(["first-order", "overshoot", "short", "constant", "noise", "at the band"])
    tau = float(rng.uniform(0.005, 0.5))
    s = np.clip(t - t[k], 0.0, None)
    reach = float(rng.choice([1.0, 0.85, 0.95]))  # 0.85: never 90 % of the step
    if shape == "first-order":
        y = r[0] + (r - r[0]) * reach * (1 - np.exp(-s / tau))
    elif shape == "overshoot":
        y = r[0] + (r - r[0]) * (1 - np.exp(-s / tau) * np.cos(s / tau * 3))
    elif shape == "short":
        y = r[0] + (r - r[0]) * reach * np.clip(s / tau, 0, 1)
    elif shape == "constant":
        y = np.full(n, float(rng.normal()))
    elif shape == "noise":
        y = r + rng.normal(0, 0.5, n)
    else:  # an error of exactly 10 % of the step (inside the settling band) or the next double (outside) for a while
        band = 0.1 * abs(r[-1] - r[0])
        y = r - float(rng.choice([band, np.nextafter(band, np.inf)])) * (s > 0) * (s < tau)
    if shape != "at the band":
        y = y + rng.normal(0, float(rng.choice([0.0, 1e-3])), n)
    if rng.random() < 0.05:
        y[int(rng.integers(0, n))] = np.nan
    if rng.random() < 0.02:
        r[int(rng.integers(0, n))] = np.nan
    return t, y, r


@pytest.fixture(scope="module")
def library():
    return load_library()


def test_each_c_metric_equals_its_python_definition_on_random_windows(library):
    rng = np.random.default_rng(20261224)
    kinds = list(KINDS)
    metrics = NativeWindowMetrics(library, kinds)
    checked = {kind: set() for kind in kinds}  # the kinds of value each metric gave: a number, NaN, zero
    for _ in range(WINDOWS):
        t, y, r = drawn_window(rng)
        width = int(rng.integers(2, 5))
        j_y, j_r = rng.choice(width, size=2, replace=False)
        rows = rng.normal(size=(len(t), width))
        rows[:, j_y], rows[:, j_r] = y, r
        got = metrics(t, rows, slice(0, len(t)), int(j_y), int(j_r))
        want = np.array([METRICS[kind](t, y, r) for kind in kinds])
        np.testing.assert_array_equal(got, want, err_msg=f"window of {len(t)} samples")
        for kind, value in zip(kinds, got):
            checked[kind].add("nan" if np.isnan(value) else "zero" if value == 0 else "number")
    assert all("number" in seen and "nan" in seen for seen in checked.values()), checked


def test_a_window_of_the_rows_and_metrics_without_a_c_kernel_go_through_numpy(library):
    """A window inside a longer run (its slice of the rows) and rmse (NumPy's pairwise sum): what
    window_metrics computes on the same slices."""
    rng = np.random.default_rng(7)
    kinds = ["rmse", "overshoot_pct", "steady_state_error", "rmse", "settling_time_s"]
    metrics = NativeWindowMetrics(library, kinds)
    for _ in range(200):
        t, y, r = drawn_window(rng)
        if len(t) < 10:
            continue
        rows = np.column_stack([r, rng.normal(size=len(t)), y])
        window = slice(int(rng.integers(0, len(t) // 2)), int(rng.integers(len(t) // 2 + 1, len(t) + 1)))
        got = metrics(t, rows, window, 2, 0)
        want = window_metrics(kinds, t[window], y[window], r[window])
        np.testing.assert_array_equal(got, np.array(want))


def test_arrays_the_c_metrics_cannot_read_are_refused(library):
    metrics = NativeWindowMetrics(library, ["overshoot_pct"])
    t = np.arange(10.0)
    with pytest.raises(ValueError, match="C-contiguous float64"):
        metrics(t, np.zeros((10, 2), dtype=np.float32), slice(0, 10), 0, 1)
    with pytest.raises(ValueError, match="non-empty window"):
        metrics(t, np.zeros((10, 2)), slice(5, 5), 0, 1)


def test_a_sweep_runs_metrics_are_those_tcpa_fmi_run_reports(design_fmus):
    """SampleRunner (the C loop, the metrics in C) against Master.run_case and results.case_metrics (what
    ``tcpa-fmi run`` writes to metrics.json), for every case of ch3_2_step and two sampled plants."""
    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.results import case_metrics
    from tcpa_fmi.orchestration.scenario import load_scenario
    from tcpa_fmi.orchestration.sweeps.runner import SampleRunner

    scenario = load_scenario("ch3_2_step")
    runner = SampleRunner(scenario, design_fmus)
    try:
        assert runner.master.native_library is not None
        for factor in (0.85, 1.15):
            for case in scenario.cases():
                values = {"plant.b0": runner.master.start_values(case)["plant"]["b0"] * factor}
                got = runner.run(case, values)
                overrides = {"plant.b0": values["plant.b0"]}
                with Master(scenario, design_fmus, overrides=overrides) as master:
                    want = case_metrics(master.scenario, master.run_case(case))
                np.testing.assert_array_equal(got, [want[name] for name in runner.metric_names])
    finally:
        runner.close()
