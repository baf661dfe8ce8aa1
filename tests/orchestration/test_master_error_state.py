"""After an FMU returns fmi2Error the master only frees it (or resets it): never fmi2Terminate (FMI 2.0 2.1.5).

The native FMUs refuse any call the state machine does not allow in the error state and log
"<instance>: fmi2Terminate: instance is in the error state after: ..."; a master that terminated a failed
instance logged that line after every failed run.
"""

from __future__ import annotations

import logging

import pytest

from tcpa_fmi.orchestration.errors import SimulationError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.runner import run_scenario
from tcpa_fmi.orchestration.scenario import find_case, load_scenario

UNSTABLE = {"plant.a0": -1e6}
"""TcpaPlant with a fast real pole in the right half plane: y overflows to a non-finite value at t = 10.876 s of ch3_2_step."""
CASE = "controller-PI_amplitude-1"


def fmu_records(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "tcpa_fmi.orchestration.master"]


@pytest.mark.parametrize("loop", ["native", "python"])
def test_a_run_whose_fmu_fails_mid_run_raises_and_never_terminates_the_failed_instance(design_fmus, caplog, loop):
    caplog.set_level(logging.DEBUG, logger="tcpa_fmi.orchestration.master")
    with pytest.raises(SimulationError, match=r"plant fmi2GetReal failed at t = 10\.876 s with status error"):
        run_scenario(load_scenario("ch3_2_step"), design_fmus, None, overrides=UNSTABLE, cases=[CASE], figures=False,
                     loop=loop)
    messages = fmu_records(caplog)
    assert any("plant: output y = " in m and "is not finite at t = 10.876" in m for m in messages), messages
    assert not [m for m in messages if "Terminate" in m or "error state" in m]


def test_a_failed_instance_is_reset_for_the_next_run_and_only_the_others_are_terminated(design_fmus, caplog):
    """The master keeps working after the failure: the next run resets the plant out of the error state and
    fails the same way (the same FMU, the same start values); closing terminates the instances that did not
    fail and frees them all."""
    caplog.set_level(logging.DEBUG, logger="tcpa_fmi.orchestration.master")
    scenario = load_scenario("ch3_2_step")
    terminated = []
    with Master(scenario, design_fmus, UNSTABLE) as master:
        for _ in range(2):
            with pytest.raises(SimulationError, match=r"at t = 10\.876 s with status error"):
                master.run_case(find_case(scenario, CASE))
        for name, instance in master._instances.items():
            terminate = instance.fmu.terminate
            instance.fmu.terminate = lambda name=name, terminate=terminate: (terminated.append(name), terminate())[1]
    assert sorted(terminated) == sorted(set(scenario.components) - {"plant"})
    messages = fmu_records(caplog)
    assert sum("is not finite at t = 10.876" in m for m in messages) == 2
    assert not [m for m in messages if "Terminate" in m or "error state" in m]


def test_a_sweep_sample_that_fails_is_recovered_by_reset_and_never_terminated(design_fmus, caplog):
    """The sweep's runner (one per worker thread): a failing sample, reset, a good sample, close."""
    from tcpa_fmi.orchestration.sweeps.runner import SampleRunner

    caplog.set_level(logging.DEBUG, logger="tcpa_fmi.orchestration.master")
    scenario = load_scenario("ch3_2_step")
    case = find_case(scenario, CASE)
    runner = SampleRunner(scenario, design_fmus)
    try:
        with pytest.raises(SimulationError, match=r"at t = 10\.876 s with status error"):
            runner.run(case, UNSTABLE)
        runner.recover()
        recovered = runner.run(case, {"plant.a0": 836.9})
    finally:
        runner.close()
    fresh = SampleRunner(scenario, design_fmus)
    try:
        clean = fresh.run(case, {"plant.a0": 836.9})  # the preset's a0, in a runner that never failed
    finally:
        fresh.close()
    assert recovered.tolist() == clean.tolist()
    messages = fmu_records(caplog)
    assert not [m for m in messages if "Terminate" in m or "error state" in m]
