"""``--fmi 3``: the scenarios run with this project's native FMI 3.0 FMUs give the FMI 2.0 results.

Both builds come from one source (``fmus/<Name>/model.c`` over the runtime's FMI 2.0 or 3.0 adapter), so every
recorded signal must agree within 1e-12 of its range (the bound of issue 26), in the C loop and the Python loop.
The slow tier runs ``tcpa-fmi reproduce --fmi 3`` and expects every thesis claim reproduced.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.locations import fmi3_dir
from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario
from tests.conftest import REPO, shared_folder

BOUND = 1e-12
"""Largest difference between the FMI 3.0 and the FMI 2.0 run, a fraction of each signal's range."""
STOP_TIME = 5.0
"""[s] of each compared run (the scenarios' first seconds: steps, saturation, events at 1 s and later)."""
SCENARIOS = ("ch2_ident", "ch3_2_step", "ch3_3_dob", "ch3_4_step", "ch4_2_2dof", "ch4_3_arm")
"""The identification, PI, DOB, IMC, 2-DOF and arm loops: each FMU of this project runs in one of them."""


def _build(out: Path) -> None:
    """Every FMU of this project, native, for this platform only: FMI 2.0 into ``out``, FMI 3.0 into its fmi3/."""
    from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
    from tcpa_fmi.fmu.native_build import PLATFORMS_OF, build_native_fmu
    from tests.fmus.foreign.build import host_platform

    for source in sorted(p.parent for p in (REPO / "fmus").glob("*/model.c")):
        slave = load_slave_class(source)
        for version, dest in ((2, out), (3, fmi3_dir(out))):
            host = tuple(p for p in PLATFORMS_OF[version] if p.folder == host_platform(version))
            build_native_fmu(source, dest, slave, resolve_parameters(slave), platforms=host, fmi_version=version)


@pytest.fixture(scope="module")
def both_versions(tmp_path_factory) -> Path:
    """A build folder with the native FMI 2.0 FMUs in it and the FMI 3.0 ones in its ``fmi3/``."""
    return shared_folder(tmp_path_factory, "fmi2_and_fmi3_native", _build)


def _runs(scenario, folder: Path, loop: str):
    cases = scenario.cases()
    with Master(scenario, folder, loop=loop) as master:
        versions = {master.interfaces[name].fmi_version for name in scenario.components}
        return versions, [master.run_case(case, STOP_TIME) for case in (cases[0], cases[-1])]


@pytest.mark.parametrize("loop", ["native", "python"])
@pytest.mark.parametrize("scenario_id", SCENARIOS)
def test_fmi3_runs_agree_with_fmi2(both_versions, scenario_id, loop):
    scenario = load_scenario(scenario_id)
    v2, fmi2 = _runs(scenario, both_versions, loop)
    v3, fmi3 = _runs(scenario, fmi3_dir(both_versions), loop)
    assert v2 == {2} and v3 == {3}
    for a, b in zip(fmi2, fmi3):
        assert a.dtype == b.dtype
        for column in a.dtype.names:
            span = float(np.ptp(a[column]))
            worst = float(np.max(np.abs(a[column] - b[column])))
            assert worst <= BOUND * span or worst == 0.0, (scenario_id, column, worst, span)


def _read(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="") as file:
        rows = list(csv.reader(file))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def test_run_fmi3_from_the_command_line_writes_the_fmi2_results(both_versions, tmp_path):
    results = {}
    for version in (2, 3):
        out = tmp_path / f"fmi{version}"
        assert main(["run", "ch3_2_step", "--fmi", str(version), "--fmu-dir", str(both_versions),
                     "--out", str(out)]) == 0
        results[version] = {p.name: _read(p) for p in sorted((out / "ch3_2_step").glob("*.csv"))}
    assert results[2].keys() == results[3].keys() and len(results[2]) == 18
    for name, columns in results[2].items():
        for column, values in columns.items():
            worst = float(np.max(np.abs(values - results[3][name][column])))
            assert worst <= BOUND * float(np.ptp(values)) or worst == 0.0, (name, column)


def test_fmi3_with_the_python_flavor_exits_2(both_versions, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "ch3_2_step", "--fmi", "3", "--flavor", "python", "--fmu-dir", str(both_versions),
                 "--out", str(out)]) == 2
    assert "FMI 3.0 FMUs are native only" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_reproduce_fmi3_reproduces_every_claim(both_versions, tmp_path, capsys):
    assert main(["reproduce", "--fmi", "3", "--no-build", "--fmu-dir", str(both_versions), "--jobs", "2",
                 "--out", str(tmp_path / "results")]) == 0
    found = re.search(r"(\d+) of (\d+) thesis claims reproduced", capsys.readouterr().out)
    assert found and found.group(1) == found.group(2) == "37", found and found.group(0)
