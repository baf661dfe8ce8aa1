"""Every FMU's model description is complete and self-describing (issue 6, deliverable 5)."""

from __future__ import annotations

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from tcpa_fmi.fmu.build import fmu_sources, load_slave_class
from tests.conftest import REPO

SOURCES = fmu_sources(REPO / "fmus")
NAMES = [s.name for s in SOURCES]


@pytest.fixture(scope="module")
def descriptions(fmu_dir):
    return {name: read_model_description(str(fmu_dir / f"{name}.fmu")) for name in NAMES}


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_fmu_passes_fmpy_validation_with_a_1ms_default_experiment(name, fmu_dir, descriptions):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []
    md = descriptions[name]
    assert md.defaultExperiment.stepSize == "0.001" or float(md.defaultExperiment.stepSize) == 0.001
    assert md.description


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_variables_carry_descriptions_units_causality_variability_initial(name, descriptions):
    md = descriptions[name]
    table = {v.name: v for v in load_slave_class(REPO / "fmus" / name).variables}
    units = {u.name for u in md.unitDefinitions}
    assert [v.name for v in md.modelVariables] == list(table)
    for var in md.modelVariables:
        spec = table[var.name]
        assert var.description, var.name
        assert var.causality == spec.causality, var.name
        if spec.unit and spec.type == "Real":
            assert var.unit == spec.unit and spec.unit in units, var.name
            assert f"[{spec.unit}]" in var.description, var.name
        if spec.causality == "parameter":
            assert var.variability == ("tunable" if spec.tunable else "fixed"), var.name
            assert var.initial == "exact" and var.start is not None, var.name
        if spec.causality == "input":
            assert var.start is not None, var.name


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_output_dependencies_are_declared_and_name_only_inputs(name, descriptions):
    md = descriptions[name]
    table = {v.name: v for v in load_slave_class(REPO / "fmus" / name).variables}
    outputs = {u.variable.name: u for u in md.outputs}
    assert set(outputs) == {n for n, v in table.items() if v.causality == "output"}
    assert {u.variable.name for u in md.initialUnknowns} == set(outputs)
    for out_name, unknown in outputs.items():
        assert unknown.dependencies is not None, out_name
        declared = {v.name for v in unknown.dependencies}
        assert declared == set(table[out_name].depends_on), out_name
        assert all(table[d].causality == "input" for d in declared), out_name


def _stepper(fmu_dir, name, instance):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_dir / f"{name}.fmu")),
                    modelIdentifier=name, instanceName=instance)
    fmu.instantiate()
    return md, fmu


def _run(md, fmu, steps=300):
    """Initialise, then step with the reference-case inputs (time axis compressed 10x, so 0.3 s sees
    their changes) held; return the outputs at every step."""
    from tcpa_fmi.orchestration.validation import _held, input_spec

    signals = input_spec().get(md.modelName, {})
    inputs = {v.name: v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rows = []
    for k in range(steps):
        t = k * 0.001
        for name, vr in inputs.items():
            fmu.setReal([vr], [_held(signals.get(name, [[0.0, 0.0]]), t * 10, left=False)])
        rows.append(fmu.getReal(outputs))
        fmu.doStep(t, 0.001)
    return rows


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_reset_returns_the_fmu_to_its_initial_behaviour_and_two_instances_coexist(name, fmu_dir):
    md, first = _stepper(fmu_dir, name, "first")
    _, second = _stepper(fmu_dir, name, "second")
    before = _run(md, first)
    other = _run(md, second)
    first.reset()
    after = _run(md, first)
    assert after == before
    assert other == before
    for fmu in (first, second):
        fmu.terminate()
        fmu.freeInstance()
