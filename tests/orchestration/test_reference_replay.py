"""Every scenario replayed onto its committed reference results, as ``tcpa-fmi validate`` replays it.

Each case of each scenario is co-simulated with the native FMUs and the master's default (C) loop and
compared with ``orchestration/reference_results/<id>/<case>.csv`` by
:func:`tcpa_fmi.orchestration.validation.check_scenario`: FMPy's band comparison at 1e-6 of each signal's range,
no outlier.  The frequency response sweep is not replayed (``tcpa-fmi validate`` says so too): its
properties are tested in ``test_identify_fra.py``.
"""

from __future__ import annotations

import shutil

import pytest
from fmpy.util import read_csv

from tcpa_fmi.orchestration.results import write_case_csv
from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario
from tcpa_fmi.orchestration.validation import REFERENCE_RESULTS, check_scenario

SCENARIOS = available_scenarios()
REPLAYED = [name for name in SCENARIOS if load_scenario(name).fra is None]


def test_every_replayed_scenario_and_only_those_have_references():
    assert sorted(p.name for p in REFERENCE_RESULTS.iterdir() if p.is_dir()) == sorted(REPLAYED)


@pytest.mark.parametrize("scenario_id", REPLAYED, ids=REPLAYED)
def test_scenario_replays_onto_its_committed_reference(native_fmu_dir, scenario_id):
    scenario = load_scenario(scenario_id)
    cases = {case.name for case in scenario.cases()}
    assert cases == {p.stem for p in (REFERENCE_RESULTS / scenario_id).glob("*.csv")}
    problems = check_scenario(scenario, native_fmu_dir)
    assert problems == [], "\n".join(str(p) for p in problems)


def test_a_reference_one_percent_off_is_found(native_fmu_dir, tmp_path):
    """The replay would see a 1 % change: ch3_2_step's references with plant.y of one case scaled by 1.01."""
    scenario = load_scenario("ch3_2_step")
    shutil.copytree(REFERENCE_RESULTS / scenario.id, tmp_path / scenario.id)
    path = tmp_path / scenario.id / f"{scenario.cases()[0].name}.csv"
    reference = read_csv(str(path))
    reference["plant.y"] *= 1.01
    write_case_csv(path, reference)
    problems = check_scenario(scenario, native_fmu_dir, root=tmp_path)
    assert [(p.subject, p.variable) for p in problems] == [(f"{scenario.id}/{scenario.cases()[0].name}", "plant.y")]
