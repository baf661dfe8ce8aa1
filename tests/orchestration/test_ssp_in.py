"""SSP in: ``tcpa-fmi run SYSTEM.ssp`` (:mod:`tcpa_fmi.orchestration.ssp_in`).

- the round trip: ``export-ssp`` of a ch3_2_step case, then ``run`` of the package, gives the case's CSV
  byte for byte (and its metrics);
- a package written here by hand, not by ``export-ssp``: ForeignPlant in a nested system, its gain from one of
  two ``.ssv`` parameter sets through an ``.ssm`` mapping (a linear transformation), the controller's values
  inline; its run equals, byte for byte, the same system written as a scenario file with the mapped values;
- bad input: a malformed SSD (exit 2 naming the entry and the element), a ``../`` entry, no step size, an
  unknown parameter set: each exits 2 and writes nothing.
"""

from __future__ import annotations

import dataclasses
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.orchestration import api
from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.ssp import export_ssp
from tcpa_fmi.orchestration.ssp_in import SspError, open_ssp
from tests.fmus.foreign.build import GAIN

CASE = "controller-PI-AW_amplitude-6"
STOP = 4.0
"""[s]: the step at 1 s, the saturation and the linear loop after it."""

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
MAPPING_FACTOR = 2.0
"""The .ssm maps ``plant.motor_gain`` (the sets' bare ``motor_gain`` under the rig's binding prefix ``plant.``) to
ForeignPlant's ``plant.gain`` = 2 motor_gain + 0.5."""
MAPPING_OFFSET = 0.5
SETS = {"nominal": (GAIN - MAPPING_OFFSET) / MAPPING_FACTOR, "weak": (0.5 * GAIN - MAPPING_OFFSET) / MAPPING_FACTOR}
"""Parameter set name -> ``motor_gain`` in its .ssv: ForeignPlant's own gain, and half of it."""
CONTROLLER = {"Kp": 80.0, "Ki": 20.0, "anti_windup": True}
REFERENCE = {"kind": "step", "start_time": 1.0, "offset": 0.0, "amplitude": 3.0}


def _ssv(name: str, parameters: dict[str, float]) -> str:
    rows = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in parameters.items())
    return (f'<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" '
            f'name="{name}"><ssv:Parameters>{rows}</ssv:Parameters></ssv:ParameterSet>')


def _inline(name: str, values: dict) -> str:
    def typed(v):
        if isinstance(v, bool):
            return f'<ssv:Boolean value="{"true" if v else "false"}"/>'
        if isinstance(v, str):
            return f'<ssv:String value="{v}"/>'
        return f'<ssv:Real value="{v!r}"/>'
    rows = "".join(f'<ssv:Parameter name="{k}">{typed(v)}</ssv:Parameter>' for k, v in values.items())
    return (f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" '
            f'name="{name}"><ssv:Parameters>{rows}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
            f'</ssd:ParameterBinding></ssd:ParameterBindings>')


def _hand_ssd(stop: float = STOP, experiment_annotation: str = "") -> str:
    """reference -> controller -> rig (a nested system: plant, ForeignPlant) -> controller, as another tool
    would write it: the plant's ports reached through the rig's connectors, its gain bound through .ssv files
    and an .ssm mapping."""
    rig_bindings = "".join(
        f'<ssd:ParameterBinding source="resources/{name}.ssv" prefix="plant.">'
        f'<ssd:ParameterMapping source="resources/motor.ssm"/></ssd:ParameterBinding>' for name in SETS)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" xmlns:ssv="{SSV}" xmlns:ssm="{SSM}"
    version="1.0" name="hand_loop" generationTool="a text editor">
  <ssd:System name="top">
    <ssd:Elements>
      <ssd:Component name="reference" source="resources/Reference.fmu">
        <ssd:Connectors><ssd:Connector name="r" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        {_inline("common", REFERENCE)}
      </ssd:Component>
      <ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="resources/PiController.fmu">
        <ssd:Connectors>
          <ssd:Connector name="r" kind="input"/><ssd:Connector name="y" kind="input"/>
          <ssd:Connector name="v" kind="output"/>
        </ssd:Connectors>
        {_inline("common", CONTROLLER)}
      </ssd:Component>
      <ssd:System name="rig">
        <ssd:Connectors>
          <ssd:Connector name="drive" kind="input"/><ssd:Connector name="displacement" kind="output"/>
        </ssd:Connectors>
        <ssd:ParameterBindings>{rig_bindings}</ssd:ParameterBindings>
        <ssd:Elements>
          <ssd:Component name="plant" source="resources/plant/ForeignPlant.fmu">
            <ssd:Connectors>
              <ssd:Connector name="voltage" kind="input"/><ssd:Connector name="position" kind="output"/>
            </ssd:Connectors>
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="drive" endElement="plant" endConnector="voltage"/>
          <ssd:Connection startElement="plant" startConnector="position" endConnector="displacement"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="reference" startConnector="r" endElement="controller" endConnector="r"/>
      <ssd:Connection startElement="controller" startConnector="v" endElement="rig" endConnector="drive"/>
      <ssd:Connection startElement="rig" startConnector="displacement" endElement="controller" endConnector="y"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop!r}">{experiment_annotation}</ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


SSM_TEXT = (f'<?xml version="1.0" encoding="UTF-8"?><ssm:ParameterMapping xmlns:ssm="{SSM}" xmlns:ssc="{SSC}" '
            f'version="1.0"><ssm:MappingEntry source="plant.motor_gain" target="plant.gain"><ssc:LinearTransformation '
            f'factor="{MAPPING_FACTOR!r}" offset="{MAPPING_OFFSET!r}"/></ssm:MappingEntry></ssm:ParameterMapping>')


def _write_package(path: Path, ssd: str, fmus: dict[str, Path], extra: dict[str, str] | None = None) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for entry, fmu in fmus.items():
            zf.write(fmu, entry)
        for entry, text in (extra or {}).items():
            zf.writestr(entry, text)
    return path


@pytest.fixture(scope="module")
def hand_package(native_fmu_dir, foreign_fmus, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("hand_ssp")
    extra = {f"resources/{name}.ssv": _ssv(name, {"motor_gain": gain})
             for name, gain in SETS.items()}
    extra["resources/motor.ssm"] = SSM_TEXT
    fmus = {"resources/Reference.fmu": native_fmu_dir / "Reference.fmu", "resources/PiController.fmu":
            native_fmu_dir / "PiController.fmu", "resources/plant/ForeignPlant.fmu": foreign_fmus[2]}
    return _write_package(folder / "hand.ssp", _hand_ssd(), fmus, extra)


def test_export_then_run_gives_the_case_csv_byte_for_byte(native_fmu_dir, tmp_path, capsys):
    full = load_scenario("ch3_2_step")
    scenario = dataclasses.replace(full, stop_time=STOP, start_time=0.5, metrics=tuple(
        dataclasses.replace(m, window=(0.5 if m.kind != "steady_state_error" else 3.0, STOP)) for m in full.metrics))
    package = export_ssp(scenario, CASE, native_fmu_dir, tmp_path / "ch3_2_step.ssp")
    reference = api.run(scenario, cases=[CASE], out=tmp_path / "scenario", fmu_dir=native_fmu_dir)
    assert main(["run", str(package), "--out", str(tmp_path / "ssp")]) == 0
    printed = capsys.readouterr().out
    written = tmp_path / "ssp" / "ch3_2_step" / f"{CASE}.csv"
    expected = tmp_path / "scenario" / "ch3_2_step" / f"{CASE}.csv"
    assert written.read_bytes() == expected.read_bytes()
    assert written.read_text().splitlines()[1].startswith("0.5,")  # the scenario's start time travelled
    result = api.run_ssp(package)
    assert result.metrics[CASE] == reference.metrics[CASE]
    assert "overshoot_pct" in printed


def test_hand_written_package_flattens_the_rig_and_maps_the_chosen_set(hand_package):
    with open_ssp(hand_package, parameter_set="weak", step_size=1e-3) as system:
        s = system.scenario
        assert system.parameter_sets == ("common", "nominal", "weak")
        assert not system.exported
        assert set(s.components) == {"reference", "controller", "rig_plant"}
        assert set(s.connections) == {("reference.r", "controller.r"), ("controller.v", "rig_plant.voltage"),
                                      ("rig_plant.position", "controller.y")}
        assert s.components["rig_plant"].parameters == {"gain": 0.5 * GAIN}  # prefix plant. prepended, then mapped
        assert s.components["controller"].parameters == CONTROLLER  # its only set applies
        assert (s.start_time, s.stop_time) == (0.0, STOP)
        assert s.metrics == ()
    with open_ssp(hand_package, step_size=1e-3) as system:
        assert system.scenario.components["rig_plant"].parameters == {"gain": 0.5 * GAIN}  # every set: the last (weak) wins
        assert system.scenario.components["controller"].parameters == CONTROLLER


def _as_scenario_file(folder: Path, native_fmu_dir: Path, foreign: Path, gain: float) -> Path:
    def table(values):
        return ", ".join(f"{k} = {str(v).lower() if isinstance(v, bool) else repr(v).replace(chr(39), chr(34))}"
                         for k, v in values.items())
    text = f"""id = "hand_loop"
stop_time = {STOP!r}
step_size = 0.001
connections = [["reference.r", "controller.r"], ["rig_plant.position", "controller.y"],
               ["controller.v", "rig_plant.voltage"]]
record = ["reference.r", "rig_plant.position", "controller.v"]
[components.reference]
fmu = "Reference"
parameters = {{ {table(REFERENCE)} }}
[components.controller]
fmu = "PiController"
parameters = {{ {table(CONTROLLER)} }}
[components.rig_plant]
fmu = "{foreign}"
parameters = {{ gain = {gain!r} }}
"""
    path = folder / "hand_loop.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("parameter_set, gain", [("nominal", GAIN), ("weak", 0.5 * GAIN)])
def test_hand_written_package_runs_as_the_same_scenario_file(hand_package, native_fmu_dir, foreign_fmus, tmp_path,
                                                              parameter_set, gain):
    """Each parameter set's run equals, byte for byte, the scenario file with ForeignPlant's gain as mapped."""
    code = main(["run", str(hand_package), "--parameter-set", parameter_set, "--step-size", "0.001",
                 "--out", str(tmp_path / "ssp")])
    assert code == 0
    written = tmp_path / "ssp" / "hand_loop" / f"{parameter_set}.csv"
    scenario = _as_scenario_file(tmp_path, native_fmu_dir, foreign_fmus[2], gain)
    expected = api.run(scenario, out=tmp_path / "toml", fmu_dir=native_fmu_dir).results["nominal"]
    assert written.read_text().splitlines()[0] == '"time","reference.r","rig_plant.position","controller.v"'
    lines = written.read_text().splitlines()
    assert len(lines) == len(expected) + 1
    np.testing.assert_array_equal(np.loadtxt(written, delimiter=",", skiprows=1),
                                  np.column_stack([expected[n] for n in expected.dtype.names]))


def test_the_two_parameter_sets_give_different_loops(hand_package):
    runs = {name: api.run_ssp(hand_package, parameter_set=name, step_size=1e-3).results[name] for name in SETS}
    nominal, weak = (runs[n]["rig_plant.position"] for n in SETS)
    assert np.max(np.abs(nominal - weak)) > 0.1  # [%]: half the plant gain changes the loop


def _package_with(tmp_path: Path, ssd: str, extra: dict[str, str] | None = None) -> Path:
    return _write_package(tmp_path / "bad.ssp", ssd, {}, extra)


def test_malformed_ssd_exits_2_naming_the_entry_and_element(tmp_path, capsys):
    ssd = _hand_ssd().replace('<ssd:Connector name="r" kind="output">', '<ssd:Connector name="r" kind="sideways">')
    package = _package_with(tmp_path, ssd)
    assert main(["run", str(package), "--step-size", "0.001", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "SystemStructure.ssd" in err and "ssd:Connector" in err and "sideways" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_ssd_that_is_not_xml_names_the_entry_and_line(tmp_path, capsys):
    package = _package_with(tmp_path, "<ssd:SystemStructureDescription")
    assert main(["run", str(package), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "SystemStructure.ssd: line 1: not well-formed XML" in err


def test_dotdot_entry_is_refused_before_anything_is_unpacked(tmp_path, capsys):
    package = tmp_path / "evil.ssp"
    with zipfile.ZipFile(package, "w") as zf:
        zf.writestr("SystemStructure.ssd", _hand_ssd())
        zf.writestr("../escaped.txt", "out of the folder")
    assert main(["run", str(package), "--step-size", "0.001", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "'../escaped.txt'" in err and "refused" in err
    assert not (tmp_path.parent / "escaped.txt").exists()
    assert not (tmp_path / "out").exists()


def test_missing_step_size_exits_2_saying_so(hand_package, tmp_path, capsys):
    assert main(["run", str(hand_package), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "SSP 1.0 has no communication step" in err and "--step-size" in err
    assert not (tmp_path / "out").exists()


def test_unknown_parameter_set_names_the_sets(hand_package, tmp_path, capsys):
    assert main(["run", str(hand_package), "--parameter-set", "heavy", "--step-size", "0.001",
                 "--out", str(tmp_path / "out")]) == 2
    assert "no parameter set named 'heavy' (have: common, nominal, weak)" in capsys.readouterr().err


def test_source_leaving_the_package_is_refused(tmp_path):
    ssd = _hand_ssd().replace('source="resources/Reference.fmu"', 'source="../Reference.fmu"')
    with pytest.raises(SspError, match=r"source = '\.\./Reference\.fmu'.*'\.\.'"):
        with open_ssp(_package_with(tmp_path, ssd), step_size=1e-3):
            pass
