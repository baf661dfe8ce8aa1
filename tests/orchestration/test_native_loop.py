"""The native master loop (orchestration/core/cosim.c through tcpa_fmi.orchestration.native_loop) against the Python loop.

Every scenario, with either FMU flavor: the recorded arrays are bit-identical
(np.array_equal on every column).  The runs are 2 s of simulated time of a
compressed copy of the scenario (the reference's step, pulse period and
multistep hold shortened, the events moved to t = 1 s), so the loop moves and
each event-free segment boundary is crossed; the last case of each scenario is
the one run (saturation, observer on, the arm's five FMUs and so on).  A failing FMU call raises the same
SimulationError from both loops.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.orchestration.errors import ScenarioError, SimulationError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import Event, Scenario, available_scenarios, load_scenario, parse_scenario

STOP_TIME = 2.0
EVENT_TIME = 1.0
SHORT_TIMES = {"start_time": 0.25, "hold": 0.4, "period": 0.8}
"""Reference parameters [s] shortened to at most these values."""
FLAVORS = ("python", "native")


@pytest.fixture(scope="module")
def flavor_dirs(fmu_dir, native_fmu_dir, tmp_path_factory) -> dict[str, Path]:
    """``python``: the pythonfmu flavor; ``native``: the native FMUs, pythonfmu for those without a model.c."""
    mixed = tmp_path_factory.mktemp("mixed_flavors")
    for fmu in fmu_dir.glob("*.fmu"):
        native = native_fmu_dir / fmu.name
        shutil.copy2(native if native.is_file() else fmu, mixed / fmu.name)
    return {"python": fmu_dir, "native": mixed}


def shortened(scenario: Scenario) -> Scenario:
    """The scenario compressed into STOP_TIME: its reference's times shortened, every event at EVENT_TIME.

    So a 2 s run sees the loop move (steps, pulses and multistep levels within
    it) and crosses each event.
    """
    components = dict(scenario.components)
    reference = components.get("reference")
    if reference is not None and reference.fmu == "Reference":
        shorter = {k: min(v, SHORT_TIMES[k]) for k, v in reference.parameters.items() if k in SHORT_TIMES}
        components["reference"] = dataclasses.replace(reference, parameters={**reference.parameters, **shorter})
    return dataclasses.replace(scenario, components=components,
                               events=tuple(dataclasses.replace(e, time=EVENT_TIME) for e in scenario.events))


def run(scenario: Scenario, fmu_dir: Path, loop: str, overrides=None, case: int = -1) -> np.ndarray:
    with Master(scenario, fmu_dir, overrides, loop=loop) as master:
        return master.run_case(scenario.cases()[case], STOP_TIME)


def _native_fmus(scenario: Scenario, native_fmu_dir: Path) -> list[str]:
    return sorted({c.fmu for c in scenario.components.values() if (native_fmu_dir / f"{c.fmu}.fmu").is_file()})


@pytest.mark.parametrize("flavor", FLAVORS)
@pytest.mark.parametrize("scenario_id", available_scenarios())
def test_native_loop_is_bit_identical(scenario_id, flavor, flavor_dirs, native_fmu_dir):
    scenario = shortened(load_scenario(scenario_id))
    if flavor == "native" and not _native_fmus(scenario, native_fmu_dir):
        pytest.skip(f"no FMU of {scenario_id} has a native flavor yet")
    reference = run(scenario, flavor_dirs[flavor], "python")
    native = run(scenario, flavor_dirs[flavor], "native")
    assert native.dtype == reference.dtype
    assert len(reference) == round(STOP_TIME / scenario.step_size) + 1
    differing = [c for c in reference.dtype.names if not np.array_equal(native[c], reference[c])]
    assert not differing, f"{scenario_id}: columns differ between the native and the Python loop: {differing}"


def test_events_take_effect_at_their_step(flavor_dirs):
    """The event splits the native loop's segments where the Python loop applies it."""
    scenario = shortened(load_scenario("ch3_3_dob"))
    assert scenario.components["reference"].parameters["start_time"] < EVENT_TIME
    without = dataclasses.replace(scenario, events=())
    a, b = run(scenario, flavor_dirs["python"], "native"), run(without, flavor_dirs["python"], "native")
    k = round(EVENT_TIME / scenario.step_size)
    assert np.array_equal(a[:k], b[:k])  # applied at t = 1 s, not before
    assert not np.array_equal(a["plant.y"][k + 1:], b["plant.y"][k + 1:])


@pytest.mark.parametrize("loop", ["python", "native"])
def test_two_events_in_one_step_both_apply(loop, flavor_dirs):
    scenario = shortened(load_scenario("ch3_3_dob"))
    (event,) = scenario.events
    split = dataclasses.replace(scenario, events=tuple(Event(EVENT_TIME, {k: v}) for k, v in event.values.items())
                                + tuple(Event(EVENT_TIME, {}, {k: f}) for k, f in event.scales.items()))
    assert len(split.events) == 2
    assert np.array_equal(run(split, flavor_dirs["native"], loop), run(scenario, flavor_dirs["native"], loop))


FAILURES = {  # scenario, overrides of its first case, the failure expected
    # an output of the state-only read (the Reference's r = 2e308 after its step at 1 s)
    "state-read": ("ch3_2_step", {"reference.amplitude": 1e308, "reference.offset": 1e308,
                                  "controller.Kp": 0.0, "controller.Ki": 0.0},
                   "reference fmi2GetReal failed at t = 1 s"),
    # a feedthrough output read after the inputs are set (the PI's Kp e overflows)
    "feedthrough-read": ("ch3_2_step", {"reference.amplitude": 1e308}, "controller fmi2GetReal failed at t = 1 s"),
    # a state that became non-finite in fmi2DoStep (u = v^2 = inf), seen at the next read
    "after-step": ("ch2_ident", {"reference.levels": "1e200 1e200"}, "plant fmi2GetReal failed at t = 0.001 s"),
}


@pytest.mark.parametrize("flavor", FLAVORS)
@pytest.mark.parametrize("failure", list(FAILURES), ids=list(FAILURES))
def test_failing_call_raises_the_same_error(failure, flavor, flavor_dirs):
    scenario_id, overrides, expected = FAILURES[failure]
    scenario = load_scenario(scenario_id)
    messages = {}
    for loop in ("python", "native"):
        with pytest.raises(SimulationError) as info:
            run(scenario, flavor_dirs[flavor], loop, overrides, case=0)
        messages[loop] = str(info.value)
    assert expected in messages["python"]
    assert "is not finite" in messages["python"]  # the FMU's own log is part of the message
    assert messages["native"] == messages["python"]


def test_invalid_parameter_set_by_an_event_raises_the_same_error(flavor_dirs):
    scenario = dataclasses.replace(load_scenario("ch3_3_dob"), events=(Event(EVENT_TIME, {"plant.a0": float("nan")}),))
    messages = {}
    for loop in ("python", "native"):
        with pytest.raises(SimulationError) as info:
            run(scenario, flavor_dirs["native"], loop)
        messages[loop] = str(info.value)
    assert "plant (event) failed" in messages["python"] and "a0 = nan must be finite" in messages["python"]
    assert messages["native"] == messages["python"]


def test_unknown_loop_is_rejected(flavor_dirs):
    with pytest.raises(ValueError, match="loop = 'fortran'"):
        Master(load_scenario("ch3_2_step"), flavor_dirs["python"], loop="fortran")


def test_loop_library_is_built_once_per_source_into_the_cache(tmp_path, monkeypatch):
    from tcpa_fmi.orchestration.native_loop import build, load_library

    folders = [tmp_path / "next_to_package", tmp_path / "user_cache"]
    monkeypatch.setattr(build, "cache_dirs", lambda: folders)
    path = build.build_library()
    assert path.parent == folders[0] and path.name == build.library_name()
    assert load_library(path).cosim_run
    stamp = path.stat().st_mtime_ns
    assert build.build_library() == path and path.stat().st_mtime_ns == stamp  # reused, not rebuilt
    assert not [p for p in folders[0].iterdir() if p != path]  # no partial or leftover file
    edited = tmp_path / "cosim.c"
    edited.write_text(build.SOURCE.read_text() + "\n/* edited */\n")
    assert build.library_name(edited) != build.library_name()  # a changed source gets its own library


@pytest.mark.parametrize("start, stop, step, field", [
    (2.0, 2.0, 0.001, "start_time"), (float("nan"), 2.0, 0.001, "start_time"), (1.5, 2.0, 0.6, "step_size")],
    ids=["start-not-before-stop", "start-nan", "step-longer-than-run"])
def test_start_time_is_validated_naming_the_field(start, stop, step, field):
    data = {"id": "t0", "start_time": start, "stop_time": stop, "step_size": step,
            "components": {"plant": {"fmu": "TcpaPlant"}}}
    with pytest.raises(ScenarioError, match=rf"t0.toml: {field} = "):
        parse_scenario(Path("t0.toml"), data)


@pytest.mark.parametrize("loop", ["python", "native"])
def test_a_run_starts_at_start_time_and_counts_its_points_from_it(loop, flavor_dirs):
    """t_k = t0 + k h: the time column, setupExperiment's start time (the Reference steps at its absolute
    start_time) and the event point all count from t0."""
    t0, h = 0.5, 0.001
    scenario = dataclasses.replace(shortened(load_scenario("ch3_3_dob")), start_time=t0)
    step_at = scenario.components["reference"].parameters["start_time"] + 0.5  # 0.75 s: after t0
    components = dict(scenario.components)
    components["reference"] = dataclasses.replace(
        components["reference"], parameters={**components["reference"].parameters, "start_time": step_at})
    scenario = dataclasses.replace(scenario, components=components)
    with Master(scenario, flavor_dirs["native"], loop=loop) as master:
        result = master.run_case(scenario.cases()[-1], STOP_TIME)
    k = np.arange(round((STOP_TIME - t0) / h) + 1)
    assert np.array_equal(result["time"], t0 + k * h)
    r = result["reference.r"]
    first = int(np.argmax(r != r[0]))
    assert result["time"][first] == pytest.approx(step_at, abs=h)
    assert result["time"][first - 1] < step_at
