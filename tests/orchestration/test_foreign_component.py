"""A component from an FMU file: ForeignPlant (tests/fmus/foreign, not made by tcpa-fmi) in place of TcpaPlant.

ForeignPlant does TcpaPlant's arithmetic with preset ch3_2 (the exact zero-order hold of the same third-order
model) under its own names (input ``voltage`` [V], output ``position`` [%]).  A copy of ``ch3_2_step`` whose
plant is ``fmu = "plant/ForeignPlant.fmu"`` must reproduce the scenario's own results in both loops and with
both FMI versions.  The difference is the foreign FMU's own integration error against TcpaPlant's (the two
realisations of one exact discretisation round differently): measured 5.0e-12 % on the 6.23 % range of the
displacement (8e-13 of the range) and 9.3e-11 V on the controller's voltage; the bound is 1e-10 of each signal's
range.  Bad input (a wrong variable name, a type or unit mismatch, an FMU without this platform's binary, a
preset on a foreign FMU) exits 2 from ``tcpa-fmi run`` with its message and writes nothing.
"""

from __future__ import annotations

import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import load_scenario

BOUND = 1e-10
"""Largest difference from the own plant's results, a fraction of each signal's range (measured: 8e-13 for the
displacement, 1e-11 for the voltage)."""

RENAMED = {"plant.y": "plant.position", "plant.v": "plant.voltage"}
CASES = ("controller-PI_amplitude-6", "controller-PI-AW_amplitude-1", "controller-PI-eq15-literal_amplitude-3")
"""Cases with saturation and windup (PI at 6 %), anti-windup, and a strongly oscillating loop."""


def foreign_scenario(folder: Path, fmu: Path, plant: str | None = None, edit=None) -> Path:
    """A copy of ch3_2_step in ``folder`` whose plant is ``fmu`` (copied to ``folder/plant/``, named by a path
    relative to the scenario file), with ``edit`` applied to the text."""
    (folder / "plant").mkdir(parents=True, exist_ok=True)
    shutil.copy(fmu, folder / "plant" / "ForeignPlant.fmu")
    text = load_scenario("ch3_2_step").path.read_text(encoding="utf-8")
    text = text.replace('id = "ch3_2_step"', 'id = "ch3_2_foreign"')
    text = text.replace('fmu = "TcpaPlant"\npreset = "ch3_2"', f'fmu = "{plant or "plant/ForeignPlant.fmu"}"')
    for own, foreign in RENAMED.items():
        text = text.replace(f'"{own}"', f'"{foreign}"')
    if edit is not None:
        text = edit(text)
    path = folder / "ch3_2_foreign.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def own_results(design_fmus):
    """ch3_2_step's own results (TcpaPlant) of :data:`CASES`."""
    scenario = load_scenario("ch3_2_step")
    cases = {c.name: c for c in scenario.cases()}
    with Master(scenario, design_fmus, loop="python") as master:
        return {name: master.run_case(cases[name]) for name in CASES}


@pytest.mark.parametrize("loop", ["python", "native"])
@pytest.mark.parametrize("version", [2, 3])
def test_foreign_plant_reproduces_the_own_plant(design_fmus, foreign_fmus, own_results, tmp_path, version, loop):
    scenario = load_scenario(foreign_scenario(tmp_path, foreign_fmus[version]))
    assert scenario.components["plant"].file == (tmp_path / "plant" / "ForeignPlant.fmu").resolve()
    cases = {c.name: c for c in scenario.cases()}
    with Master(scenario, design_fmus, loop=loop) as master:
        assert master.interfaces["plant"].fmi_version == version and not master.interfaces["plant"].own
        results = {name: master.run_case(cases[name]) for name in CASES}  # one instance, reset between runs
    for name in CASES:
        own, foreign = own_results[name], results[name]
        assert len(own) == len(foreign) == 20001
        for column in own.dtype.names:
            expected, got = own[column], foreign[RENAMED.get(column, column)]
            span = max(np.ptp(expected), 1e-300)
            assert np.max(np.abs(got - expected)) <= BOUND * span, (name, column)


def test_python_and_c_loops_agree_bit_for_bit_on_fmi3(design_fmus, foreign_fmus, tmp_path):
    scenario = load_scenario(foreign_scenario(tmp_path, foreign_fmus[3]))
    case = scenario.cases()[0]
    runs = []
    for loop in ("python", "native"):
        with Master(scenario, design_fmus, loop=loop) as master:
            runs.append(master.run_case(case))
    for column in runs[0].dtype.names:
        assert np.array_equal(runs[0][column], runs[1][column]), column


def _run_cli(path: Path, out: Path, *extra: str) -> int:
    return main(["run", str(path), "--out", str(out), "--loop", "python", *extra])


def _fmu_dir_option(design_fmus: Path) -> list[str]:
    return ["--fmu-dir", str(design_fmus)]


OTHER_PLATFORM = {2: "darwin64", 3: "aarch64-darwin"}


def _without_binary(fmu: Path, folder: Path, version: int) -> Path:
    """A copy of ``fmu`` whose binary lies in another platform's folder (none for this platform)."""
    copy = folder / "NoBinary.fmu"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(copy, "w") as sink:
        for info in source.infolist():
            parts = info.filename.split("/")
            if parts[0] == "binaries" and len(parts) > 2:
                parts[1] = OTHER_PLATFORM[version]
            sink.writestr("/".join(parts), source.read(info))
    return copy


BAD = {
    "wrong variable name": (lambda t: t.replace('"plant.voltage"]', '"plant.voltag"]'),
                            r"connections\[2\] = 'plant.voltag': ForeignPlant.fmu has no variable 'voltag' "
                            r"\(closest: voltage\)"),
    "type mismatch": (lambda t: t.replace('["plant.position", "controller.y"]', '["plant.contact", "controller.y"]'),
                      r"plant.contact is a Boolean \(Boolean\), controller.y a Real \(Float64\)"),
    "unit mismatch": (lambda t: t.replace('["plant.position", "controller.y"]', '["plant.power", "controller.y"]'),
                      r"plant.power is in \[V2\], controller.y in \[%\]: a connection joins variables of one unit"),
    "preset on a foreign FMU": (lambda t: t.replace('fmu = "plant/ForeignPlant.fmu"',
                                                    'fmu = "plant/ForeignPlant.fmu"\npreset = "ch3_2"'),
                                r"components.plant.preset.*presets apply only to this project's FMUs"),
    "parameter that is not tunable in an event": (
        lambda t: t + '\n[[events]]\ntime = 5.0\nset = { "plant.gain" = 50.0 }\n',
        r"events\[0\].set = 'plant.gain': gain is a fixed parameter; an event sets only tunable parameters"),
}


@pytest.mark.parametrize("what", list(BAD))
@pytest.mark.parametrize("version", [2, 3])
def test_bad_foreign_scenario_exits_2_and_writes_nothing(design_fmus, foreign_fmus, tmp_path, capsys, version, what):
    edit, message = BAD[what]
    path = foreign_scenario(tmp_path / "scenario", foreign_fmus[version], edit=edit)
    out = tmp_path / "out"
    assert _run_cli(path, out, *_fmu_dir_option(design_fmus)) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert str(path) in err and "Traceback" not in err
    assert not out.exists() or not any(out.rglob("*"))


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_without_this_platforms_binary_exits_2_naming_its_platforms(design_fmus, foreign_fmus, tmp_path, capsys,
                                                                        version):
    folder = tmp_path / "scenario"
    folder.mkdir()
    _without_binary(foreign_fmus[version], folder, version)
    path = foreign_scenario(folder, foreign_fmus[version], plant="NoBinary.fmu")
    out = tmp_path / "out"
    assert _run_cli(path, out, *_fmu_dir_option(design_fmus)) == 2
    err = capsys.readouterr().err
    platform = OTHER_PLATFORM[version]
    assert "components.plant.fmu = 'NoBinary.fmu'" in err and "no binary for this platform" in err, err
    assert f"the FMU has binaries for: {platform}" in err, err
    assert not out.exists() or not any(out.rglob("*"))


def test_set_of_a_wrong_name_suggests_the_closest(design_fmus, foreign_fmus, tmp_path, capsys):
    path = foreign_scenario(tmp_path / "scenario", foreign_fmus[2])
    out = tmp_path / "out"
    assert _run_cli(path, out, *_fmu_dir_option(design_fmus), "--set", "plant.gian=90") == 2
    err = capsys.readouterr().err
    assert "plant.gian" in err and "closest: gain" in err, err
    assert not out.exists() or not any(out.rglob("*"))


def test_set_on_a_foreign_parameter_changes_the_run(design_fmus, foreign_fmus, tmp_path):
    scenario = load_scenario(foreign_scenario(tmp_path, foreign_fmus[3]))
    case = scenario.cases()[0]
    with Master(scenario, design_fmus, loop="native") as master:
        nominal = master.run_case(case)["plant.position"]
    with Master(scenario, design_fmus, overrides={"plant.gain": 2 * 94.44}, loop="native") as master:
        doubled = master.run_case(case)["plant.position"]
    # the closed loop settles at the reference either way, but twice the gain rises faster
    assert abs(doubled[-1] - nominal[-1]) < 0.05
    assert doubled[1500] > nominal[1500] + 0.05


def _without_dependencies(fmu: Path, folder: Path) -> Path:
    """A copy of ``fmu`` whose outputs declare no dependencies (so each depends on every input)."""
    copy = folder / "Undeclared.fmu"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(copy, "w") as sink:
        for info in source.infolist():
            data = source.read(info)
            if info.filename == "modelDescription.xml":
                text = data.decode()
                outputs = text[text.index("<Outputs>"):text.index("</Outputs>")] if "<Outputs>" in text else ""
                if outputs:
                    text = text.replace(outputs, re.sub(r' dependencies="[^"]*"', "", outputs))
                else:  # FMI 3.0: <Output valueReference=... dependencies=.../>
                    text = re.sub(r'(<Output [^>]*?) dependencies="[^"]*"', r"\1", text)
                data = text.encode()
            sink.writestr(info, data)
    return copy


@pytest.mark.parametrize("version", [2, 3])
def test_undeclared_dependencies_close_an_algebraic_loop_and_feedthrough_false_opens_it(
        design_fmus, foreign_fmus, own_results, tmp_path, version):
    folder = tmp_path / "scenario"
    folder.mkdir()
    _without_dependencies(foreign_fmus[version], folder)
    path = foreign_scenario(folder, foreign_fmus[version], plant="Undeclared.fmu")
    with pytest.raises(ScenarioError) as raised:
        Master(load_scenario(path), design_fmus, loop="python")
    text = str(raised.value)
    assert "algebraic loop" in text and "connections[1] plant.position -> controller.y" in text, text
    assert "connections[2] controller.v -> plant.voltage" in text and "feedthrough = false" in text, text
    path.write_text(path.read_text().replace('fmu = "Undeclared.fmu"', 'fmu = "Undeclared.fmu"\nfeedthrough = false'))
    scenario = load_scenario(path)
    case = {c.name: c for c in scenario.cases()}[CASES[0]]
    with Master(scenario, design_fmus, loop="native") as master:
        got = master.run_case(case)["plant.position"]
    expected = own_results[CASES[0]]["plant.y"]
    assert np.max(np.abs(got - expected)) <= BOUND * np.ptp(expected)
