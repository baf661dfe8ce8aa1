"""Portability: every closed-loop scenario in libcosim (OSP) agrees with the FMPy master.

The band, and why
-----------------
:class:`~tcpa_fmi.orchestration.master.Master` couples the FMUs Gauss-Seidel along the
signal flow; libcosim's fixed-step algorithm is Jacobi: all slaves step with
the inputs transferred after the previous step, and outputs are read after
the step.  A state-only output (plant ``y``, reference ``r``) reaches its
target at the same communication point in both engines, but an output with
direct feedthrough (controller ``v`` from ``r`` and ``y``) is, in libcosim,
computed from the inputs of the step before: one step h of delay per
connection it passes.  A change that travels through n connections therefore
shows up in libcosim up to n steps later, so the libcosim sample at t_k is
compared with the FMPy signal over the window [t_k - n h, t_k + h]
(n = number of connections of the scenario, the longest chain a change can
travel before it meets its own effect; + h for the read-before/after-step
offset of feedthrough outputs):

    min FMPy[t_k - n h, t_k + h] - w  <=  libcosim(t_k)  <=  max FMPy[...] + w

with no outliers.  The window accounts for the lag itself.  The extra
vertical margin w accounts for what a lag inside a closed loop does beyond
shifting: the delayed feedthrough changes the loop's phase by about
omega_c h (omega_c below 10 rad/s in these loops, h = 1 ms, so below 1 %),
and the loop's transients change by a fraction of that.  w = DY = 0.5 % of
the range, over the FMPy run, of the signals of the same unit in the
scenario: the same physical quantity as the loop's signal, so that a
residual that is exactly zero under Gauss-Seidel (IMC's model error
e_M = y - y_model, which under Jacobi is y_model(t - h) - y_model(t)) gets
the tolerance of the signals it is the difference of.  Measured distances
outside the lag window are at most 0.3 % of that range (logged at INFO by
the test); a 1 % change of the controller gain or a 2-3 % change of the plant
gain in one engine leaves the band (:func:`test_band_detects_a_perturbed_parameter`).

The samples k <= n are left out: libcosim reads the outputs in
initialisation mode, where the tcpa-fmi slaves still return the outputs of
before ``fmi2ExitInitializationMode`` (see :func:`test_outputs_at_t0_agree`),
and those stale values reach the next components in the first n steps.

Known exception, kept as a strict xfail that expects the band's
AssertionError (an FMU that fails to load or run is an error, not this
deviation): ch4_2_2dof.  Pid2Dof's feedforward G_FF = G_r / G_OL (model
inverse behind a 10 ms reference model) passes r to v1 with a direct gain of
about 1 / (b0 Ts_r^2) ~ 3e3 V/%.  Jacobi reads
v1 after the step, from the new controller state but the r of the step
before, so v1 is off by that gain times the change of r in one step
(~1e-3 % at 0.94 %/s), about 3 V, and the mechanics follow a different
trajectory (y about half of FMPy's after 1 s).  That is the algorithm, not an
FMU fault, but no band that is tight elsewhere admits it.

Runs are short (a few seconds of simulated time, one case per scenario) to
keep the suite fast: libcosim steps pythonfmu FMUs at about 1 ms per step.
"""

from __future__ import annotations

import logging
from functools import lru_cache
from pathlib import Path

import libcosimpy  # noqa: F401  (a test dependency: a missing libcosim is an error, not a skip)
import numpy as np
import pytest
from fmpy import read_model_description

from tcpa_fmi.fmu.build import flavor_dir
from tcpa_fmi.orchestration.libcosim_check import run_with_libcosim
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import Scenario, load_scenario

logger = logging.getLogger(__name__)

SCENARIOS = Path(__file__).resolve().parents[2] / "orchestration" / "scenarios"
OPEN_LOOP = {"ch2_fra", "ch2_ident"}
CLOSED_LOOP = sorted(p.stem for p in SCENARIOS.glob("*.toml") if p.stem not in OPEN_LOOP)
HIGH_FEEDTHROUGH = pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "Pid2Dof feedforward passes r to v1 with a gain ~3e3 V/%: Jacobi evaluates it with r one step old, "
    "v1 off by ~3 V (see the module docstring)"))
CASES = [pytest.param(s, 0, id=s, marks=HIGH_FEEDTHROUGH if s == "ch4_2_2dof" else ()) for s in CLOSED_LOOP]
CASES.append(pytest.param("ch4_2_2dof", 1, id="ch4_2_2dof-2DOF-PID", marks=HIGH_FEEDTHROUGH))
RUNS = [pytest.param(*case.values, id=case.id) for case in CASES]
"""The same runs without the xfail: what holds for every one of them, the band aside."""

DY = 0.005
"""Vertical margin of the band: fraction of the range of the signals of the same unit."""

STOP_TIME = {"ch3_3_dob": 6.0, "ch3_3_dob_lab": 6.0}
"""Simulated time [s] per scenario (default DEFAULT_STOP): 1 s past the reference step where it comes late."""
DEFAULT_STOP = 2.0


def band_outliers(time: np.ndarray, signal: np.ndarray, reference: np.ndarray,
                  lag_steps: int, margin: float) -> np.ndarray:
    """Indices k > lag_steps where ``signal`` leaves the band of ``reference`` over [t_k - lag_steps h, t_k + h].

    Parameters
    ----------
    time : ndarray
        Common time grid t_k = k h [s].
    signal, reference : ndarray
        Signal under test (libcosim) and reference signal (FMPy) on ``time``.
    lag_steps : int
        Allowed lag n in steps.
    margin : float
        Vertical margin w, in the unit of the signal.
    """
    padded = np.concatenate([np.full(lag_steps, reference[0]), reference, reference[-1:]])
    windows = np.lib.stride_tricks.sliding_window_view(padded, lag_steps + 2)
    low, high = windows.min(axis=1) - margin, windows.max(axis=1) + margin
    outside = (signal < low) | (signal > high)
    outside[:lag_steps + 1] = False  # the stale outputs at t = 0 (test_outputs_at_t0_agree) and their first echoes
    return np.flatnonzero(outside)


def margins(scenario: Scenario, fmu_dir: Path, reference: np.ndarray) -> dict[str, float]:
    """w per column: DY times the largest FMPy range among the columns of the same unit."""
    units = {}
    for column in reference.dtype.names[1:]:
        component, variable = column.split(".")
        md = _model_description(fmu_dir / f"{scenario.components[component].fmu}.fmu")
        units[column] = next(v.unit for v in md.modelVariables if v.name == variable)
    ranges = {c: float(np.ptp(reference[c])) for c in units}
    return {c: DY * max(ranges[o] for o in units if units[o] == units[c]) for c in units}


@lru_cache(maxsize=None)
def _model_description(path: Path):
    return read_model_description(str(path))


def band_report(scenario: Scenario, fmu_dir: Path, lc: np.ndarray, fm: np.ndarray) -> dict[str, tuple]:
    """Per column: (outlier indices, largest distance outside the unwidened window, margin w)."""
    n = len(scenario.connections)
    report = {}
    for column, w in margins(scenario, fmu_dir, fm).items():
        outliers = band_outliers(lc["time"], lc[column], fm[column], n, w)
        excess = band_outliers(lc["time"], lc[column], fm[column], n, 0.0)
        distance = 0.0
        if excess.size:
            padded = np.concatenate([np.full(n, fm[column][0]), fm[column], fm[column][-1:]])
            win = np.lib.stride_tricks.sliding_window_view(padded, n + 2)[excess]
            y = lc[column][excess]
            distance = float(np.max(np.maximum(win.min(axis=1) - y, y - win.max(axis=1))))
        report[column] = (outliers, distance, w)
    return report


@pytest.fixture(scope="module", params=["native", "python"])
def engine_fmu_dir(request, fmu_build):
    """Both flavors run in libcosim: the native FMUs, then the pythonfmu ones."""
    return flavor_dir(fmu_build, request.param)


@pytest.fixture(scope="module")
def runs(engine_fmu_dir):
    """Cached (scenario, case, libcosim result, FMPy result) per scenario id."""
    cache = {}

    def get(scenario_id: str, case_index: int = 0):
        key = (scenario_id, case_index)
        if key not in cache:
            scenario = load_scenario(SCENARIOS / f"{scenario_id}.toml")
            case = scenario.cases()[case_index]
            stop = STOP_TIME.get(scenario_id, DEFAULT_STOP)
            lc = run_with_libcosim(scenario, case, engine_fmu_dir, stop_time=stop)
            with Master(scenario, engine_fmu_dir) as master:
                fm = master.run_case(case, stop_time=stop)
            cache[key] = (scenario, case, lc, fm)
        return cache[key]

    return get


def test_closed_loop_scenarios_found():
    assert len(CLOSED_LOOP) >= 13 and "ch3_2_step" in CLOSED_LOOP and "ch4_3_arm" in CLOSED_LOOP


@pytest.mark.parametrize("scenario_id, case_index", RUNS)
def test_libcosim_records_the_fmpy_columns_on_the_same_time_grid(runs, scenario_id, case_index):
    scenario, case, lc, fm = runs(scenario_id, case_index)
    assert lc.dtype.names == fm.dtype.names
    assert all(lc.dtype[name] == np.float64 for name in lc.dtype.names)
    stop = STOP_TIME.get(scenario_id, DEFAULT_STOP)
    n = round(stop / scenario.step_size)
    np.testing.assert_array_equal(fm["time"], scenario.start_time + np.arange(n + 1) * scenario.step_size)
    np.testing.assert_array_equal(lc["time"], fm["time"])
    assert np.all(np.isfinite(lc.view((np.float64, len(lc.dtype.names)))))


@pytest.mark.parametrize("scenario_id, case_index", CASES)
def test_libcosim_agrees_with_fmpy(runs, engine_fmu_dir, scenario_id, case_index):
    scenario, case, lc, fm = runs(scenario_id, case_index)
    report = band_report(scenario, engine_fmu_dir, lc, fm)
    for column, (_, distance, w) in report.items():
        logger.info("%s %s %s: outside the lag window by %.3g (w = %.3g)", scenario_id, case.name, column, distance, w)
    problems = [f"{column}: {len(out)} samples outside the band (first t = {lc['time'][out[0]]:g} s, "
                f"max distance {distance:.3g} > w = {w:.3g})"
                for column, (out, distance, w) in report.items() if len(out)]
    assert not problems, f"{scenario_id} {case.name}: " + "; ".join(problems)
    # the run did something: the loop's output moved by more than the band
    output = scenario.metrics[0].output if scenario.metrics else scenario.connections[1][0]
    assert np.ptp(fm[output]) > 20 * report[output][2]


@pytest.mark.parametrize("parameter, factor, signal", [
    ("controller.Kp", 1.01, "controller.u"),
    ("plant.b0", 0.98, "plant.y"),
    ("plant.b0", 1.03, "plant.y"),
], ids=["Kp+1%", "b0-2%", "b0+3%"])
def test_band_detects_a_perturbed_parameter(runs, engine_fmu_dir, parameter, factor, signal):
    """FMPy with one parameter changed leaves libcosim's band (ch3_2_step, PI, 1 % step).

    The band is tight enough to see a 1 % change of the controller gain in u
    and a 2-3 % change of the plant gain in y; a 1 % plant-gain change is not
    seen (the PI loop's integral action keeps y within 0.4 % of its range).
    """
    scenario, case, lc, fm = runs("ch3_2_step")
    assert not any(len(out) for out, _, _ in band_report(scenario, engine_fmu_dir, lc, fm).values())
    component, variable = parameter.split(".")
    with Master(scenario, engine_fmu_dir) as master:
        nominal = master.start_values(case)[component][variable]
    with Master(scenario, engine_fmu_dir, overrides={parameter: factor * nominal}) as master:
        perturbed = master.run_case(case, stop_time=lc["time"][-1])
    outliers, distance, w = band_report(scenario, engine_fmu_dir, lc, perturbed)[signal]
    assert len(outliers) > 0, f"{parameter} x {factor}: {signal} stays within w = {w:.3g} (distance {distance:.3g})"


def test_outputs_at_t0_agree(runs):
    """libcosim reads the outputs in initialisation mode: the slaves compute them there too."""
    _, _, lc, fm = runs("ch3_2_pulse")
    for column in fm.dtype.names[1:]:
        assert lc[column][0] == pytest.approx(fm[column][0], abs=1e-9), column
