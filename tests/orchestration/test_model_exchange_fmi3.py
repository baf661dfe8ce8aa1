"""FMI 3.0 model exchange: an FMI 3.0 FMU with ``interface = "me"`` runs as its FMI 2.0 build does, in both loops.

The steppers (``orchestration/core/me_step.c`` and :class:`~tcpa_fmi.orchestration.model_exchange.PythonStepper`)
are version-free; an FMI 3.0 instance is reached through adapters of its calls to the FMI 2.0 shapes
(``fmi3_calls.c``, ``model_exchange._Fmi3MeCalls``).  Both builds of an FMU come from one model source, so the
results must agree.  Bounds as measured (this machine, RK4 at step 1e-4): ForeignPlant FMI 3.0 in ME equals its
FMI 2.0 build in ME bit for bit in both loops (with CVODE too), and its closed form within 1e-12 of range; its
contact event lands within 1e-6 s of the closed-form crossing (measured 9.4e-11 s, both loops); every own FMU of
the scenarios of ``test_fmi3_runs`` in ME with ``--fmi 3`` equals ``--fmi 2`` within the 1e-12 of range of issue
26 (measured: bit for bit, 0.0, over their first 2 s); the C loop equals the Python loop bit for bit.
"""

from __future__ import annotations

import csv
import logging
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.locations import fmi3_dir
from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.model_exchange import MeSlave
from tests.conftest import shared_folder
from tests.fmus.foreign.build import build_foreign_fmu
from tests.fmus.foreign.closed_form import crossing_time, held_response
from tests.orchestration.test_fmi3_runs import SCENARIOS as FMI3_SCENARIOS
from tests.orchestration.test_fmi3_runs import _build
from tests.orchestration.test_model_exchange import RK4, SCENARIOS, _foreign_scenario, _me_solver, _scenario, _worst

BOUND = 1e-12
"""Largest difference between the FMI 3.0 and the FMI 2.0 run in ME, a fraction of each signal's range."""
LOOPS = ("native", "python")


@pytest.fixture(scope="module")
def both_versions(tmp_path_factory) -> Path:
    """A build folder with the native FMI 2.0 FMUs in it and the FMI 3.0 ones in its ``fmi3/`` (shared with
    ``test_fmi3_runs``)."""
    return shared_folder(tmp_path_factory, "fmi2_and_fmi3_native", _build)


def _run(scenario, fmu_dir: Path, loop: str, cases=None, version: int | None = None) -> dict:
    """The results of ``cases`` (default: every case) by case name; with ``version``, every component is checked
    to run model exchange with an FMU of that FMI version."""
    with Master(scenario, fmu_dir, loop=loop) as master:
        results = {case.name: master.run_case(case) for case in (scenario.cases() if cases is None else cases)}
        if version is not None:
            for name, instance in master._instances.items():
                assert isinstance(instance.fmu, MeSlave) and instance.fmu.fmi_version == version, name
        return results


def _assert_bit_for_bit(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for case, rows in a.items():
        assert rows.dtype == b[case].dtype
        for column in rows.dtype.names:
            np.testing.assert_array_equal(rows[column], b[case][column], err_msg=f"{case} {column}")


@pytest.mark.parametrize("loop", LOOPS)
def test_foreign_plant_fmi3_in_model_exchange_equals_its_fmi2_build_bit_for_bit(foreign_fmus, tmp_path, loop):
    """ForeignPlant in ME with RK4, its voltage stepped 0 -> 10 V at 0.1 s: the FMI 3.0 build gives the FMI 2.0
    build's numbers, and both the closed form of the held input within 1e-12 of range."""
    results = {}
    for version in (2, 3):
        folder = tmp_path / f"fmi{version}"
        folder.mkdir()
        results[version] = _run(_foreign_scenario(foreign_fmus[version], folder, RK4), folder, loop, version=version)
    _assert_bit_for_bit(results[2], results[3])
    rows = next(iter(results[3].values()))
    reference = held_response(rows["time"], [0.0, 0.1], [0.0, 10.0])
    assert np.max(np.abs(rows["plant.position"] - reference)) <= 1e-12 * np.ptp(reference)


@pytest.mark.parametrize("loop", LOOPS)
def test_foreign_plant_fmi3_with_cvode_equals_its_fmi2_build_bit_for_bit(foreign_fmus, tmp_path, loop):
    """The same with CVODE (rtol 1e-8): SUNDIALS calls the FMU through the same adapters (the C loop) or FMPy's
    FMU3Model (the Python loop)."""
    results = {}
    for version in (2, 3):
        folder = tmp_path / f"fmi{version}"
        folder.mkdir()
        results[version] = _run(_foreign_scenario(foreign_fmus[version], folder, {"method": "cvode"}), folder, loop,
                                version=version)
    _assert_bit_for_bit(results[2], results[3])


@pytest.mark.parametrize("loop", LOOPS)
def test_foreign_plant_fmi3_contact_event_lands_on_the_closed_form_crossing(tmp_path, caplog, loop):
    """ForeignPlant FMI 3.0's contact at 5 % (about 1.7 s for 10 V), located by its event indicator through
    fmi3GetEventIndicators: within 1e-6 s of the closed form, logged once, handled by fmi3UpdateDiscreteStates."""
    fmu = build_foreign_fmu(tmp_path / "fmu", 3, contact_limit=5.0)
    with caplog.at_level(logging.INFO, logger="tcpa_fmi.orchestration.model_exchange"):
        rows = next(iter(_run(_foreign_scenario(fmu, tmp_path, RK4), tmp_path, loop, version=3).values()))
    times = [float(m.group(1)) for r in caplog.records
             if (m := re.search(r"state event at t = (\S+) s", r.getMessage()))]
    assert len(times) == 1, times
    assert abs(times[0] - crossing_time(5.0, 10.0, 0.1)) <= 1e-6
    assert rows["plant.position"][-1] > 5.0


def _all_in_me(name: str, stop_time: float):
    """The shipped scenario ``name`` cut to ``stop_time`` [s] with every component in ME (RK4 at 1e-4; TcpaLabPlant
    at its CS sub-step)."""
    data = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    step = float(data["step_size"])
    return _scenario(name, min(stop_time, float(data["stop_time"])),
                     {component: _me_solver(table, step) for component, table in data["components"].items()})


@pytest.mark.parametrize("name", FMI3_SCENARIOS)
def test_own_fmus_fmi3_in_model_exchange_equal_fmi2_in_the_c_loop(both_versions, name):
    """Every case of the identification, PI, DOB, IMC, 2-DOF and arm loops over 2 s, every component in ME:
    each FMU of this project runs ME in one of them."""
    fmi2 = _run(_all_in_me(name, 2.0), both_versions, "native", version=2)
    fmi3 = _run(_all_in_me(name, 2.0), fmi3_dir(both_versions), "native", version=3)
    worst = _worst(fmi2, fmi3)
    assert max(worst.values()) <= BOUND, worst


def test_own_fmus_fmi3_in_model_exchange_equal_fmi2_in_the_python_loop(both_versions):
    """ch3_2_step over 2 s, every component in ME, its first and last case (PI at 1 %, PI-eq15-literal at 6 %)."""
    scenario = _all_in_me("ch3_2_step", 2.0)
    cases = [scenario.cases()[0], scenario.cases()[-1]]
    fmi2 = _run(scenario, both_versions, "python", cases, version=2)
    fmi3 = _run(scenario, fmi3_dir(both_versions), "python", cases, version=3)
    worst = _worst(fmi2, fmi3)
    assert max(worst.values()) <= BOUND, worst


def test_python_loop_is_the_oracle_of_the_c_loop_for_fmi3_bit_for_bit(both_versions):
    scenario = _all_in_me("ch3_2_step", 0.5)
    native = _run(scenario, fmi3_dir(both_versions), "native", version=3)
    python = _run(scenario, fmi3_dir(both_versions), "python", version=3)
    _assert_bit_for_bit(native, python)


def _me_scenario_file(folder: Path) -> Path:
    """ch3_2_step as a scenario file: 2 s, every component in ME with RK4 at 1e-4, the PI and PI-AW controllers at
    6 %, no metrics or claims (their windows are the full 20 s)."""
    text = (SCENARIOS / "ch3_2_step.toml").read_text(encoding="utf-8")
    text = text[:text.index("[metrics]")]
    text = text.replace('id = "ch3_2_step"', 'id = "ch3_2_me"').replace("stop_time = 20.0", "stop_time = 2.0")
    text = text.replace("values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]", "values = [6.0]")
    for component in ("reference", "controller", "plant"):
        text = text.replace(f"[components.{component}]\n",
                            f'[components.{component}]\ninterface = "me"\nsolver = {{ method = "rk4", step = 1e-4 }}\n')
    path = folder / "ch3_2_me.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _read(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="") as file:
        rows = list(csv.reader(file))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def test_run_fmi3_with_model_exchange_components_writes_the_fmi2_results(both_versions, tmp_path):
    """``tcpa-fmi run FILE --fmi 3`` on a scenario whose components say ``interface = "me"``."""
    scenario = _me_scenario_file(tmp_path)
    results = {}
    for version in (2, 3):
        out = tmp_path / f"fmi{version}"
        assert main(["run", str(scenario), "--fmi", str(version), "--fmu-dir", str(both_versions),
                     "--out", str(out)]) == 0
        results[version] = {p.name: _read(p) for p in sorted((out / "ch3_2_me").glob("*.csv"))}
    assert results[2].keys() == results[3].keys() and len(results[2]) == 3
    for name, columns in results[2].items():
        assert len(columns["time"]) == 2001
        for column, values in columns.items():
            worst = float(np.max(np.abs(values - results[3][name][column])))
            assert worst <= BOUND * float(np.ptp(values)) or worst == 0.0, (name, column)
