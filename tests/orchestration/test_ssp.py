"""SSP export: the package's structure, FMPy's reader, and a run of it in FMPy's SSP simulator.

How FMPy's SSP simulator (``fmpy.ssp.simulate_ssp``, 0.3.x) steps the system,
read from ``fmpy/ssp/simulation.py``:

- all connector values start at 0.0; the outputs after initialisation are not read;
- each communication step, for every component in document order: set its inputs
  from the connector values, ``doStep(t, h)``, read its outputs; only after all
  components have stepped are the connections applied.  That is Jacobi coupling:
  every input during the step from t_k holds the output read after the step
  from t_(k-1);
- the row it records with ``time = t_k`` holds the values read *after* the step
  from t_k, i.e. those of t_(k+1); t accumulates ``t += h``, so the run may take
  one step more than stop_time / h;
- the SSD's parameter bindings are read but not applied: only the
  ``parameter_set`` argument is (see :func:`tcpa_fmi.orchestration.ssp.fmpy_parameter_set`).

The orchestration runs Gauss-Seidel along the signal flow with direct
feedthrough at each communication point.  For the state outputs ``reference.r``
and ``plant.y`` both deliver the same value; the controller's ``v`` depends
directly on its inputs, so under Jacobi the plant gets it one step late: one
step of delay in the loop.
"""

from __future__ import annotations

import dataclasses
import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.ssp import SSD_NAME, export_ssp, find_case, fmpy_parameter_set

CASE = "controller-PI-AW_amplitude-6"
STOP = 4.0
"""[s]: the step at 1 s, u saturated until 2.68 s, then the linear loop where the delay acts."""
DELAYS = 1
"""Jacobi delays in the loop: controller.v -> plant.v (the only feedthrough connection)."""


@pytest.fixture(scope="module")
def exported(fmu_dir, tmp_path_factory):
    """The shortened ch3_2_step case exported, run in FMPy's SSP simulator and in the orchestration."""
    scenario = dataclasses.replace(load_scenario("ch3_2_step"), stop_time=STOP)
    case = find_case(scenario, CASE)
    path = export_ssp(scenario, case, fmu_dir, tmp_path_factory.mktemp("ssp") / "ch3_2_step.ssp")
    ssp = simulate_ssp(str(path), stop_time=STOP, step_size=scenario.step_size,
                       parameter_set=fmpy_parameter_set(path))
    with Master(scenario, fmu_dir) as master:
        start = master.start_values(case)
        ref = master.run_case(case)
    return scenario, path, ssp, ref, start


def test_package_holds_the_ssd_and_every_fmu(exported):
    scenario, path, _, _, _ = exported
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    assert SSD_NAME in names
    assert {f"resources/{c.fmu}.fmu" for c in scenario.components.values()} <= names


def test_ssd_validates_and_carries_structure_and_case_values(exported):
    scenario, path, _, _, start = exported
    ssd = read_ssd(str(path), validate=True)  # FMPy checks it against the SSP 1.0 schema
    components = {c.name: c for c in ssd.system.elements}
    assert {n: c.source for n, c in components.items()} == {
        n: f"resources/{c.fmu}.fmu" for n, c in scenario.components.items()}
    connections = {(f"{c.startElement}.{c.startConnector}", f"{c.endElement}.{c.endConnector}")
                   for c in ssd.system.connections}
    assert connections == set(scenario.connections)
    assert ("v", "output") in {(k.name, k.kind) for k in components["controller"].connectors}
    values = {n: {p.name: p.value for b in c.parameterBindings for s in b.parameterValues for p in s.parameters}
              for n, c in components.items()}
    assert values["reference"]["amplitude"] == "6.0"
    assert values["controller"]["anti_windup"] == "true"
    assert set(values["plant"]) == set(start["plant"])
    assert float(values["plant"]["a0"]) == start["plant"]["a0"]


def test_fmpy_parameter_set_is_typed_for_fmpy(exported):
    _, path, _, _, start = exported
    parameters = {p.name: p.value for p in fmpy_parameter_set(path).parameters}
    assert parameters["controller.anti_windup"] is True  # FMPy would read the string "false" as true
    assert parameters["reference.amplitude"] == 6.0
    assert "reference.kind" not in parameters  # a String equal to the FMU's start value is left to the FMU
    assert start["reference"]["kind"] == "step"


def test_fmpy_ssp_run_agrees_with_the_orchestration_within_one_step_of_delay(exported):
    """plant.y and the controller outputs of FMPy's SSP run against the orchestration's run.

    plant.y, at physical time (FMPy's row k is t_(k+1)): the plant sees each
    controller output one step late (one Jacobi delay), so while u saturates
    the response is the orchestration's shifted by exactly h, and overall
    |y_ssp(t) - y(t)| <= DELAYS * max_k |y(t_(k+1)) - y(t_k)| + 1e-9, the
    change of y over one step at its steepest.  Measured: the bound is reached
    (4.04e-3 %) at the steepest point during saturation, where the shift is
    exact; after saturation the deviation is below 2.5e-3 % and decays.

    Controller outputs v, u, u_c, row k of both runs (inputs of the same
    communication point t_k): FMPy reads them after the controller's step, so
    the integrator is one step ahead, and the y it was given is one step
    behind (the loop delay): two steps of offset, band
    2 * max_k |s(t_(k+1)) - s(t_k)| + 1e-9, the maximum taken over the steps
    where the reference is continuous (both runs see the step of r at the
    same point t_k = 1 s).  Measured: 0.58 to 0.60 of the band.
    """
    scenario, _, ssp, ref, _ = exported
    n = len(ref) - 1
    assert len(ssp) >= n
    ssp = ssp[:n]
    np.testing.assert_allclose(ssp["time"], ref["time"][:n], atol=1e-9)

    y_ssp, y = ssp["plant.y"], ref["plant.y"][1:]
    band = DELAYS * np.max(np.abs(np.diff(ref["plant.y"]))) + 1e-9
    assert np.max(np.abs(y_ssp - y)) <= band
    saturated = ref["controller.u"][1:] >= 100.0
    assert saturated.sum() > 1000  # the case saturates for 1.68 s
    np.testing.assert_allclose(y_ssp[saturated], ref["plant.y"][:-1][saturated], rtol=0, atol=1e-12)
    assert np.abs(y_ssp - y)[ref["time"][1:] > 2.75].max() < 0.7 * band

    continuous = np.diff(ref["reference.r"]) == 0
    for name in ("controller.v", "controller.u", "controller.u_c"):
        steps = np.abs(np.diff(ref[name]))[continuous]
        band = 2 * np.max(steps) + 1e-9
        deviation = np.max(np.abs(ssp[name] - ref[name][:n]))
        assert deviation <= band, name


def test_cli_exports_the_first_case_by_default(fmu_dir, tmp_path):
    out = tmp_path / "step.ssp"
    assert main(["export-ssp", "ch3_2_step", "-o", str(out), "--fmu-dir", str(fmu_dir)]) == 0
    first = load_scenario("ch3_2_step").cases()[0].name
    assert read_ssd(str(out)).system.description == first


def test_cli_rejects_an_unknown_case(fmu_dir, tmp_path, capsys):
    out = tmp_path / "x.ssp"
    code = main(["export-ssp", "ch3_2_step", "-o", str(out), "--case", "PI-7", "--fmu-dir", str(fmu_dir)])
    assert code == 2
    assert "case = 'PI-7'" in capsys.readouterr().err
    assert not out.exists()


def test_scenario_with_events_is_rejected(fmu_dir, tmp_path):
    with pytest.raises(ScenarioError, match="events"):
        export_ssp(load_scenario("ch3_3_dob"), None, fmu_dir, tmp_path / "dob.ssp")
    assert not (tmp_path / "dob.ssp").exists()
