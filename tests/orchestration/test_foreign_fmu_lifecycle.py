"""The lifecycle of a foreign FMU in the master: one instance per process where its modelDescription says
``canBeInstantiatedOnlyOncePerProcess="true"``.

ForeignPlant (tests/fmus/foreign) is copied with that attribute added to its ``<CoSimulation>`` element; ch3_2_step
with it as the plant runs two cases on one Master (one instance, reset between them), and a second Master in the
same process is refused while the first holds the instance, and accepted once the first is closed.
"""

from __future__ import annotations

import pytest
from tcpa_fmi.orchestration import fmu_interface
from tcpa_fmi.orchestration.fmu_interface import FmuInterfaceError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario

from tests.fmus.foreign.build import GUID, fmu_entries, write_fmu
from tests.orchestration.test_foreign_component import foreign_scenario


def _once_per_process_copy(fmu, folder):
    entries = fmu_entries(fmu)
    text = entries["modelDescription.xml"].decode("utf-8")
    patched = text.replace('<CoSimulation modelIdentifier="ForeignPlant"',
                           '<CoSimulation modelIdentifier="ForeignPlant" canBeInstantiatedOnlyOncePerProcess="true"')
    assert patched != text
    entries["modelDescription.xml"] = patched.encode("utf-8")
    folder.mkdir(parents=True, exist_ok=True)
    return write_fmu(folder / "ForeignPlant.fmu", entries)


def test_an_fmu_instantiable_once_per_process_runs_in_one_instance(design_fmus, foreign_fmus, tmp_path):
    fmu = _once_per_process_copy(foreign_fmus[2], tmp_path / "once")
    scenario = load_scenario(foreign_scenario(tmp_path / "scenario", fmu))
    cases = scenario.cases()[:2]
    with Master(scenario, design_fmus, loop="native") as master:
        assert master.interfaces["plant"].once_per_process
        results = []
        for case in cases:
            results.append(master.run_case(case))
            assert list(fmu_interface._ONCE_HELD) == [GUID]  # one claim, held across the runs
        with pytest.raises(FmuInterfaceError, match="canBeInstantiatedOnlyOncePerProcess"):
            Master(scenario, design_fmus, loop="native")
        assert list(fmu_interface._ONCE_HELD) == [GUID]  # the refused Master took nothing away
    assert GUID not in fmu_interface._ONCE_HELD  # released on close
    assert all(len(rows) == 20001 for rows in results)
    with Master(scenario, design_fmus, loop="native") as again:  # free again: a new Master may instantiate it
        rows = again.run_case(cases[1])
    for column in rows.dtype.names:
        assert (rows[column] == results[1][column]).all(), column
