"""The variable tables of tcpa_fmi.fmu.interfaces: one TOML per FMU, read without pythonfmu."""

from __future__ import annotations

from pathlib import Path

import pytest
from fmpy import simulate_fmu

from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.build import build_fmu, fmu_sources, load_interface
from tcpa_fmi.fmu.variables import SAMPLE_PERIOD_DESCRIPTION

REPO = Path(__file__).resolve().parents[2]


def test_every_fmu_source_has_a_table_and_every_table_a_source():
    assert interfaces.names() == [source.name for source in fmu_sources(REPO / "fmus")]


@pytest.mark.parametrize("name", interfaces.names())
def test_a_table_is_consistent(name):
    fmu = interfaces.load(name)
    names = [v.name for v in fmu.variables]
    assert fmu.name == name and len(set(names)) == len(names)
    inputs = set(fmu.names("input"))
    for output in fmu.variables:
        if output.causality == "output":
            assert output.depends_on is not None and set(output.depends_on) <= inputs, output
    assert fmu.sampled == (names[-1] == "Ts" and fmu.variable("Ts").description == SAMPLE_PERIOD_DESCRIPTION)


def test_an_unknown_fmu_names_the_known_ones():
    with pytest.raises(interfaces.InterfaceError, match="PiController"):
        interfaces.load("NoSuchFmu")
    with pytest.raises(Exception, match="NoSuchFmu"):
        load_interface(REPO / "fmus" / "NoSuchFmu")


def test_a_pythonfmu_fmu_runs_again_after_its_first_extraction_is_deleted(tmp_path):
    """fmpy deletes the extracted folder after a run; the bundled package stays imported in this process."""
    fmu = build_fmu(REPO / "fmus" / "PiController", tmp_path)
    first = simulate_fmu(str(fmu), stop_time=0.01, step_size=0.001)
    second = simulate_fmu(str(fmu), stop_time=0.01, step_size=0.001)
    assert list(first["u_c"]) == list(second["u_c"])


def test_the_slaves_run_without_scipy():
    """fmus/README "Known issues": an FMU importing SciPy can abort its host; the slaves use NumPy only."""
    import subprocess
    import sys

    code = ("import sys; from pathlib import Path; from tcpa_fmi.fmu.build import load_slave_class, fmu_sources\n"
            "for source in fmu_sources(Path('fmus')):\n"
            "    s = load_slave_class(source.resolve())(instance_name='x')\n"
            "    s.enter_initialization_mode(); s.exit_initialization_mode(); s.do_step(0.0, 0.001)\n"
            "assert not [m for m in sys.modules if m.split('.')[0] == 'scipy'], 'scipy imported'\n")
    subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True)
