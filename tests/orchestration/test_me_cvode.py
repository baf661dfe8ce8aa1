"""CVODE in the C loop: model-exchange components with ``solver = { method = "cvode" }`` run by
``orchestration/core/me_cvode.c`` on FMPy's SUNDIALS 7, against the Python loop's CVODE (fmpy.sundials) as oracle.

Bounds as measured (this machine, FMPy 0.3.32, SUNDIALS 7): the C loop's CVODE gives the Python loop's numbers
bit for bit (the same library through the same calls in the same order), for ch3_2_step with every component in
ME and for ForeignPlant's contact; ForeignPlant's contact is located by CVODE's root finding within 1e-6 s of the
closed-form crossing (measured 3.8e-12 s); the controller's sample time events land exactly on their times: the ME
controller with CVODE gives its CS outputs bit for bit; an FMI 3.0 FMU's CVODE in the C loop gives its FMI 2.0
build's numbers bit for bit; a CVODE failure fails the step in both loops, logged with CVODE's time.
"""

from __future__ import annotations

import ctypes
import logging
import re

import numpy as np
import pytest
from tcpa_fmi.orchestration import model_exchange
from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.master import Master

from tests.fmus.foreign.build import build_foreign_fmu
from tests.fmus.foreign.closed_form import crossing_time
from tests.orchestration.test_model_exchange import _foreign_scenario, _run, _scenario

CVODE = {"method": "cvode", "rtol": 1e-8}


def _loop_of(scenario, fmu_dir, loop: str = "native") -> str:
    with Master(scenario, fmu_dir, loop=loop) as master:
        return master.loop


def _assert_equal(native: dict, python: dict) -> None:
    for case, rows in native.items():
        for column in rows.dtype.names:
            np.testing.assert_array_equal(rows[column], python[case][column], err_msg=f"{case} {column}")


def test_cvode_runs_in_the_c_loop_where_fmpy_sundials_7_loads(native_fmu_dir, caplog):
    functions, reason = model_exchange.load_sundials()
    assert functions is not None, reason
    with caplog.at_level(logging.WARNING):
        assert _loop_of(_scenario("ch3_2_step", 0.2, {"plant": CVODE}), native_fmu_dir) == "native"
    assert not [r for r in caplog.records if "cvode" in r.getMessage()]


def test_a_sundials_of_another_major_version_is_refused(monkeypatch):
    """The version check itself: SUNDIALSGetVersionNumber's answer decides, not FMPy's presence."""
    from fmpy.sundials import libraries

    real = libraries.sundials_core

    class Core:
        """sundials_core with SUNDIALSGetVersionNumber answering 6.7.0."""

        def __getattr__(self, name):
            if name == "SUNDIALSGetVersionNumber":
                return _VERSION_6
            return getattr(real, name)

    monkeypatch.setattr(libraries, "sundials_core", Core())
    functions, reason = model_exchange.load_sundials()
    assert functions is None
    assert "version 6.7.0" in reason


@ctypes.CFUNCTYPE(ctypes.c_int, *[ctypes.POINTER(ctypes.c_int)] * 3, ctypes.c_char_p, ctypes.c_int)
def _VERSION_6(major, minor, patch, label, length):
    """SUNDIALSGetVersionNumber of a SUNDIALS 6.7.0."""
    major[0], minor[0], patch[0] = 6, 7, 0
    return 0


def test_cvode_in_the_c_loop_equals_the_python_loop_bit_for_bit(native_fmu_dir):
    """ch3_2_step with the reference, the controller (no continuous state: CVODE's dummy state, the sample
    time events) and the plant in ME with CVODE, through the scenario's events, 18 cases of 2 s."""
    me = {"reference": CVODE, "controller": CVODE, "plant": CVODE}
    scenario = _scenario("ch3_2_step", 2.0, me)
    assert _loop_of(scenario, native_fmu_dir) == "native"
    _assert_equal(_run(scenario, native_fmu_dir, "native"), _run(_scenario("ch3_2_step", 2.0, me), native_fmu_dir,
                                                                 "python"))


def test_cvode_time_events_land_exactly_on_their_times(native_fmu_dir):
    """The PI controller (Ts = 1 ms) in ME with CVODE, at a communication step of 4 Ts, samples at its own Ts
    through time events (nextEventTime) inside each step: its rows equal its CS run's (four samples per step
    with the inputs held) bit for bit, which they could not if a sample landed off its time."""
    def coarse(data):
        data["step_size"] = 0.004

    cs = _run(_scenario("ch3_2_step", 2.0, {}, coarse), native_fmu_dir)
    me = _run(_scenario("ch3_2_step", 2.0, {"controller": CVODE}, coarse), native_fmu_dir)
    _assert_equal(cs, me)
    both = {"controller": CVODE, "plant": CVODE}  # and the C loop is the Python loop's, events inside the steps
    _assert_equal(_run(_scenario("ch3_2_step", 2.0, both, coarse), native_fmu_dir, "native"),
                  _run(_scenario("ch3_2_step", 2.0, both, coarse), native_fmu_dir, "python"))


@pytest.mark.parametrize("loop", ["native", "python"])
def test_cvode_locates_the_contact_state_event_by_root_finding(native_fmu_dir, tmp_path, caplog, loop):
    """ForeignPlant's contact at 5 % (reached at about 1.7 s for 10 V): located within 1e-6 s, logged once with
    its time; the C loop's rows equal the Python loop's."""
    fmu = build_foreign_fmu(tmp_path / "fmu", 2, contact_limit=5.0)
    with caplog.at_level(logging.INFO, logger="tcpa_fmi.orchestration.model_exchange"):
        rows = next(iter(_run(_foreign_scenario(fmu, tmp_path, CVODE), native_fmu_dir, loop).values()))
    times = [float(m.group(1)) for r in caplog.records
             if (m := re.search(r"state event at t = (\S+) s", r.getMessage()))]
    assert len(times) == 1, times
    assert abs(times[0] - crossing_time(5.0, 10.0, 0.1)) <= 1e-6
    assert rows["plant.position"][-1] > 5.0
    other = next(iter(_run(_foreign_scenario(fmu, tmp_path, CVODE), native_fmu_dir,
                           "python" if loop == "native" else "native").values()))
    np.testing.assert_array_equal(rows["plant.position"], other["plant.position"])


def test_cvode_in_the_c_loop_runs_fmi3_as_fmi2_bit_for_bit(native_fmu_dir, foreign_fmus, tmp_path):
    """ForeignPlant FMI 3.0 in ME with CVODE in the C loop (its calls through fmi3_calls.c's adapters, its
    nominals through fmi3GetNominalsOfContinuousStates) equals its FMI 2.0 build's run."""
    rows = {}
    for version in (2, 3):
        folder = tmp_path / f"fmi{version}"
        folder.mkdir()
        scenario = _foreign_scenario(foreign_fmus[version], folder, CVODE)
        assert _loop_of(scenario, native_fmu_dir) == "native"
        rows[version] = next(iter(_run(scenario, native_fmu_dir, "native").values()))
    np.testing.assert_array_equal(rows[3]["plant.position"], rows[2]["plant.position"])


@pytest.mark.parametrize("loop", ["native", "python"])
def test_a_cvode_failure_fails_the_step_and_is_logged_with_its_time(native_fmu_dir, caplog, loop):
    """A maximum step of 1e-9 s: CVODE's 100000 steps per call end at t = 1e-4 s short of the first communication
    point (CV_TOO_MUCH_WORK); the step fails with fmi2Error and the log names CVODE's failure and its time."""
    scenario = _scenario("ch3_2_step", 0.003, {"plant": {"method": "cvode", "step": 1e-9}})
    with (caplog.at_level(logging.ERROR, logger="tcpa_fmi.orchestration.model_exchange"),
          pytest.raises(SimulationError, match="plant fmi2DoStep failed at t = 0 s with status error")):
        _run(scenario, native_fmu_dir, loop)
    assert any(re.search(r"plant: CVODE step .*failed", r.getMessage()) for r in caplog.records)
    if loop == "native":
        assert any("CVODE returned -1" in r.getMessage() and "t = 0.0001 s" in r.getMessage() for r in caplog.records)
