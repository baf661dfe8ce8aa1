"""The master's start-value call arrays (built once per component, refilled where a plan's values differ) set
what a fresh master sets: runs on one master, in any order of values and layouts, equal fresh runs bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np

from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import find_case, load_scenario

CASE = "controller-PI_amplitude-1"
STOP = 2.0


def with_starts(plan, values):
    """``plan`` with the plant's start values ``values`` (variable -> value) replaced in place."""
    components = []
    for entry in plan.components:
        starts = tuple(dataclasses.replace(s, value=values[s.variable]) if entry.name == "plant" and s.variable in values
                       else s for s in entry.starts)
        components.append(dataclasses.replace(entry, starts=starts))
    return dataclasses.replace(plan, components=tuple(components))


def fresh_rows(scenario, fmu_dir, case, values):
    with Master(scenario, fmu_dir, overrides={f"plant.{k}": v for k, v in values.items()}) as master:
        return master.run_plan(master.plan(case), STOP)[1].copy()


def test_runs_on_one_master_with_refilled_start_values_equal_fresh_masters_bit_for_bit(design_fmus):
    scenario = load_scenario("ch3_2_step")
    case = find_case(scenario, CASE)
    draws = [{"b0": 1.1, "a0": 0.9}, {"b0": 0.8, "a0": 1.2}, {"b0": 1.1, "a0": 0.9}, {"b0": 0.8}]
    with Master(scenario, design_fmus) as master:
        nominal = master.start_values(case)["plant"]
        values = [{k: nominal[k] * f for k, f in draw.items()} for draw in draws]
        plan = master.plan(case)
        got = [master.run_plan(with_starts(plan, v), STOP)[1].copy() for v in values]
        # a plan of other start variables (fewer recorded outputs too) rebuilds them; then back to the first
        fewer = dataclasses.replace(plan, components=tuple(
            dataclasses.replace(e, starts=e.starts[1:]) if e.name == "plant" else e for e in plan.components))
        master.run_plan(fewer, STOP)
        again = master.run_plan(with_starts(plan, values[1]), STOP)[1].copy()
    expected = [fresh_rows(scenario, design_fmus, case, v) for v in values]
    for rows, want in zip(got, expected):
        np.testing.assert_array_equal(rows, want)
    np.testing.assert_array_equal(again, expected[1])
    assert not np.array_equal(got[0], got[1])  # the sampled values reach the plant
