"""A run's start in C (orchestration/core/cosim_start.c, native_loop/start.py): the reset and initialisation
calls of FMI 2.0 co-simulation instances in one call, with the Python start's runs and errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import find_case, load_scenario

CASE = "controller-PI_amplitude-1"
STOP = 1.0


def run_rows(master, case):
    return master.run_plan(master.plan(case), STOP)[1].copy()


def test_the_c_start_sets_what_the_python_start_sets_run_after_run(design_fmus):
    """Three runs on one master (a fresh start, then two after a reset) equal the same runs started call by call
    in Python, bit for bit."""
    scenario = load_scenario("ch3_2_step")
    cases = [find_case(scenario, name) for name in (CASE, "controller-PI-AW_amplitude-6", CASE)]
    with Master(scenario, design_fmus) as native, Master(scenario, design_fmus) as python:
        python._start_native = python._start_python  # the same master, started one FMI call at a time
        got = [run_rows(native, case) for case in cases]
        assert native._start is not None  # the C start ran
        want = [run_rows(python, case) for case in cases]
    for rows, expected in zip(got, want):
        np.testing.assert_array_equal(rows, expected)
    assert not np.array_equal(got[0], got[1])


@pytest.mark.parametrize("override, message", [
    ({"plant.b0": math.nan}, "b0 = nan must be finite"),
    ({"plant.order": 0}, "order = 0 must be 1, 2 or 3"),  # an Integer start value: fmi2SetInteger
], ids=["real", "integer"])
def test_an_invalid_parameter_fails_the_c_start_as_it_fails_the_python_start(design_fmus, override, message):
    scenario = load_scenario("ch3_2_step")
    case = find_case(scenario, CASE)
    errors = {}
    for loop in ("native", "python"):
        with Master(scenario, design_fmus, overrides=override, loop=loop) as master:
            with pytest.raises(SimulationError) as raised:
                run_rows(master, case)
            errors[loop] = str(raised.value)
    assert errors["native"] == errors["python"]
    assert errors["native"].startswith("plant (exitInitializationMode) failed: fmi2ExitInitializationMode failed "
                                       "with status 3 (error).") and message in errors["native"]


def test_a_master_whose_c_start_failed_runs_the_next_case_as_a_fresh_master(design_fmus):
    """The failed instance is reset out of its error state by the next C start; the run equals a fresh one."""
    scenario = load_scenario("ch3_2_step")
    case = find_case(scenario, CASE)
    with Master(scenario, design_fmus) as master:
        plan = master.plan(case)
        bad = plan.__class__(**{**plan.__dict__, "components": tuple(
            entry.__class__(**{**entry.__dict__, "starts": tuple(
                s.__class__(**{**s.__dict__, "value": math.nan}) if s.variable == "b0" else s for s in entry.starts)})
            if entry.name == "plant" else entry for entry in plan.components)})
        with pytest.raises(SimulationError, match="b0 = nan must be finite"):
            master.run_plan(bad, STOP)
        after = master.run_plan(plan, STOP)[1].copy()
    with Master(scenario, design_fmus) as fresh:
        np.testing.assert_array_equal(after, run_rows(fresh, case))
