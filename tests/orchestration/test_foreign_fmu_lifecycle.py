"""The lifecycle of a foreign FMU in the master: one instance per process where its modelDescription says
``canBeInstantiatedOnlyOncePerProcess="true"``.

ForeignPlant (tests/fmus/foreign) is copied with that attribute added to its ``<CoSimulation>`` element; ch3_2_step
with it as the plant runs two cases on one Master (one instance, reset between them), and a second Master in the
same process is refused while the first holds the instance, and accepted once the first is closed; a sweep
of it on two worker processes equals the same sweep in one process.  A build whose ``fmi2Reset`` fails is freed
and instantiated anew between runs, and each run equals a fresh instance's.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest
from tcpa_fmi.orchestration import api, fmu_interface
from tcpa_fmi.orchestration.fmu_interface import FmuInterfaceError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario

from tests.fmus.foreign.build import GUID, build_foreign_fmu, fmu_entries, write_fmu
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


def test_an_fmu_instantiable_once_per_process_sweeps_on_two_workers_as_in_one_process(design_fmus, foreign_fmus,
                                                                                      tmp_path):
    """Each worker process holds the one instance it may make, reset between its runs: the two-worker sweep's
    rows equal those of the same sweep of the unmarked FMU in this process."""
    once = load_scenario(foreign_scenario(tmp_path / "once", _once_per_process_copy(foreign_fmus[2], tmp_path / "f")))
    plain = load_scenario(foreign_scenario(tmp_path / "plain", foreign_fmus[2]))
    case = once.cases()[0].name
    swept = {label: api.sweep(scenario, ["plant.gain=pct:10"], 6, cases=[case], workers=workers,
                              fmu_dir=design_fmus, out=tmp_path / label)
             for label, scenario, workers in (("two", once, 2), ("one", plain, 1))}
    assert swept["two"].summary["failed_runs"] == 0 and swept["two"].summary["samples"] == 6
    assert (swept["two"].out_dir / "samples.csv").read_bytes() == (swept["one"].out_dir / "samples.csv").read_bytes()


def test_an_fmu_instantiable_once_per_process_sweeps_on_a_worker_of_two_threads_in_one_instance(
        design_fmus, foreign_fmus, tmp_path):
    """A ``dask worker`` runs as many threads as its machine has cores; the threads share the one instance
    (one batch at a time), and the rows equal the one-process sweep's."""
    from distributed import LocalCluster

    once = load_scenario(foreign_scenario(tmp_path / "once", _once_per_process_copy(foreign_fmus[2], tmp_path / "f")))
    plain = load_scenario(foreign_scenario(tmp_path / "plain", foreign_fmus[2]))
    case = once.cases()[0].name
    alone = api.sweep(plain, ["plant.gain=pct:10"], 8, cases=[case], workers=1, fmu_dir=design_fmus,
                      out=tmp_path / "alone")
    with LocalCluster(n_workers=1, threads_per_worker=2, dashboard_address=None) as cluster:
        threaded = api.sweep(once, ["plant.gain=pct:10"], 8, cases=[case], scheduler=cluster.scheduler_address,
                             fmu_dir=design_fmus, out=tmp_path / "threads")
    assert threaded.summary["failed_runs"] == 0
    assert (threaded.out_dir / "samples.csv").read_bytes() == (alone.out_dir / "samples.csv").read_bytes()


def test_an_fmu_whose_reset_fails_is_freed_and_instantiated_anew_between_runs(design_fmus, tmp_path, caplog):
    fmu = build_foreign_fmu(tmp_path / "refusing", 2, refuse_reset=True)
    scenario = load_scenario(foreign_scenario(tmp_path / "scenario", fmu))
    first, second = scenario.cases()[:2]
    with caplog.at_level(logging.INFO, logger="tcpa_fmi.orchestration.master"):
        with Master(scenario, design_fmus, loop="native") as master:
            runs = [master.run_case(case, 2.0) for case in (first, second, first)]
    renewed = [r for r in caplog.records if "reset failed; freeing the instance and instantiating it anew" in r.message]
    assert len(renewed) == 2  # before the second and the third run
    with Master(scenario, design_fmus, loop="native") as fresh:
        alone = fresh.run_case(first, 2.0)
    for column in alone.dtype.names:
        np.testing.assert_array_equal(runs[2][column], alone[column], err_msg=column)
        np.testing.assert_array_equal(runs[0][column], alone[column], err_msg=column)
    assert not np.array_equal(runs[1]["plant.position"], alone["plant.position"])  # the second case is another
