"""Short fuzz of every FMU in both flavors (the long run: benchmarks/fuzz_fmus.py)."""

from __future__ import annotations

import math

import pytest

from tcpa_fmi.fmu.build import fmu_sources
from tests.conftest import REPO
from tests.fmus.fuzzing import PARAMETER_VALUES, FuzzedFmu, input_ranges

NAMES = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]
FLAVORS = ["native", "python"]
INPUT_STEPS = {"native": 20_000, "python": 5_000}
PARAMETER_STEPS = 100


@pytest.fixture(scope="module")
def fuzzed(fmu_dir, native_fmu_dir):
    opened = {}

    def get(flavor, name):
        if (flavor, name) not in opened:
            folder = native_fmu_dir if flavor == "native" else fmu_dir
            opened[flavor, name] = FuzzedFmu(folder / f"{name}.fmu")
        return opened[flavor, name]

    yield get
    for fmu in opened.values():
        fmu.close()


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("flavor", FLAVORS)
def test_random_inputs_never_give_a_non_finite_output(fuzzed, flavor, name):
    fmu = fuzzed(flavor, name)
    ranges, _ = input_ranges(REPO / "fmus" / name)
    outcome = fmu.fuzz_inputs(INPUT_STEPS[flavor], seed=7, ranges=ranges)
    assert outcome.problem is None, outcome.problem
    # every step done: no FMU stops on these inputs (fmus/README, the long fuzz), an error status would end the run
    assert outcome.accepted and outcome.steps == INPUT_STEPS[flavor], outcome.messages[-3:]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("flavor", FLAVORS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
def test_non_finite_input_is_refused_naming_it(fuzzed, flavor, name, value):
    fmu = fuzzed(flavor, name)
    if not fmu.inputs:
        pytest.skip(f"{name} has no inputs")
    for var in fmu.inputs:
        outcome = fmu.non_finite_input(var.name, value)
        assert outcome.problem is None, outcome.problem


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("flavor", FLAVORS)
def test_each_parameter_at_extreme_values_is_valid_or_refused_by_name(fuzzed, flavor, name):
    fmu = fuzzed(flavor, name)
    _, typical = input_ranges(REPO / "fmus" / name)
    problems = []
    for var in fmu.parameters:
        for value in PARAMETER_VALUES.get(var.type, ()):
            outcome = fmu.fuzz_parameter(var.name, value, PARAMETER_STEPS, typical)
            if outcome.problem:
                problems.append(outcome.problem)
            elif outcome.accepted and outcome.steps != PARAMETER_STEPS:
                problems.append(f"{var.name} = {value!r} accepted, then {outcome.steps} of {PARAMETER_STEPS} steps")
            elif not outcome.accepted and outcome.steps != 0:
                problems.append(f"{var.name} = {value!r} refused after {outcome.steps} steps")
            elif var.type == "Real" and math.isnan(value) and outcome.accepted:
                problems.append(f"{var.name} = nan accepted: no Real parameter accepts NaN (fmus/README)")
    assert problems == []
