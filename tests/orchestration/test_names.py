"""Names read from files become path components only if they are plain names (orchestration/names.py).

The hostile scenario is the one of issue 25: a copy of ch3_2_step whose ``id`` is ``../../evilscen``
and one of whose controller labels is ``../../../../elsewhere/EVIL``; before the check,
``tcpa-fmi run FILE --out res`` wrote ``evilscen/`` two levels above ``res`` and ``EVIL_amplitude-*.csv``
and ``EVIL.png`` in a folder outside it.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
from pathlib import Path

import pytest

from tcpa_fmi.orchestration import cli
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.names import check_name, inside, name_problem
from tcpa_fmi.orchestration.runner import run_scenario
from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario, parse_scenario
from tests.conftest import REPO

STEP = REPO / "orchestration" / "scenarios" / "ch3_2_step.toml"

HOSTILE = [
    "", "..", ".", "../../evilscen", "../../../../elsewhere/EVIL", "a/b", "a\\b", "/etc", "\\\\server\\share",
    "C:", "C:evil", "c:\\windows", "x..y", "tab\there", "new\nline", "nul\x00byte", "bell\x07", "del\x7f",
    "CON", "con", "Prn", "aux.txt", "NUL.tar.gz", "COM1", "com9.log", "LPT1", "lpt5.csv", "CON .txt",
    "trailing.", "trailing ", "name. ",
]
LEGIT = [
    "ch3_2_step", "PI-AW", "PI-eq15-literal", "controller-PI_amplitude-1", "1.5", "-0.25", "1e-05", "sine-0.1Hz",
    "2DOF-PID", "nominal", "CONSOLE", "COM10", "LPT0", "auxiliary", "nully.csv", "x.y", "Ünïcode", "a b",
]


@pytest.mark.parametrize("name", HOSTILE, ids=repr)
def test_a_hostile_name_is_refused_naming_file_field_and_value(name):
    assert name_problem(name) is not None
    with pytest.raises(ScenarioError) as caught:
        check_name(name, "some/file.toml", "axes.controller")
    assert str(caught.value).startswith(f"some/file.toml: axes.controller = {name!r}: ")
    assert caught.value.field == "axes.controller" and caught.value.value == name


@pytest.mark.parametrize("name", LEGIT)
def test_a_plain_name_passes(name):
    assert name_problem(name) is None
    assert check_name(name, "file.toml", "id") == name


def test_a_name_that_is_not_a_string_is_refused():
    assert name_problem(3) == "must be a string, not int"


@pytest.mark.parametrize("scenario_id", available_scenarios())
def test_every_name_of_a_shipped_scenario_passes(scenario_id):
    scenario = load_scenario(scenario_id)  # parse_scenario checks each name
    names = [scenario.id, *scenario.components, *(c.fmu for c in scenario.components.values()),
             *scenario.axes, *(label for variants in scenario.axes.values() for label in variants),
             *(c.name for c in scenario.cases()), *(f.name for f in scenario.figures),
             *(m.name for m in scenario.metrics)]
    assert [n for n in names if name_problem(n) is not None] == []


def _step_data() -> dict:
    return tomllib.loads(STEP.read_text(encoding="utf-8"))


def _with(data: dict, edit) -> dict:
    edit(data)
    return data


def _rename_key(table: dict, old: str, new: str) -> None:
    table[new] = table.pop(old)


EDITS = {
    "id": lambda d: d.update(id="../up"),
    "components": lambda d: _rename_key(d["components"], "plant", "pl/ant"),
    "components.plant.fmu": lambda d: d["components"]["plant"].update(fmu="../TcpaPlant"),
    "axes": lambda d: _rename_key(d["axes"], "amplitude", "amp\\litude"),
    "axes.controller": lambda d: _rename_key(d["axes"]["controller"], "PI", "../../../../elsewhere/EVIL"),
    "axes.amplitude.values": lambda d: d["axes"]["amplitude"].update(values=["../x"]),
    "metrics.extra": lambda d: d["metrics"].setdefault("extra", {}).update(
        {"CON": {"kind": "minimum", "window": [0.0, 1.0]}}),
    "figures[0].name": lambda d: d["figures"][0].update(name="C:step"),
}


@pytest.mark.parametrize("field", EDITS)
def test_each_field_that_becomes_a_path_is_checked(field):
    data = _with(_step_data(), EDITS[field])
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(STEP, data)
    assert caught.value.field == field
    assert str(caught.value).startswith(f"{STEP}: {field} = ")


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _hostile_copy(folder: Path, scenario_id: str) -> Path:
    text = STEP.read_text(encoding="utf-8")
    assert text.count('id = "ch3_2_step"') == 1 and text.count("\nPI = {") == 1
    text = text.replace('id = "ch3_2_step"', f"id = {scenario_id!r}".replace("'", '"'))
    text = text.replace("\nPI = {", '\n"../../../../elsewhere/EVIL" = {')
    path = folder / "evil.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("scenario_id, field, value", [
    ("../../evilscen", "id", "../../evilscen"),
    ("evilscen", "axes.controller", "../../../../elsewhere/EVIL"),
], ids=["id", "case label"])
def test_the_hostile_scenario_writes_nothing_outside_out(design_fmus, tmp_path, capsys, monkeypatch,
                                                         scenario_id, field, value):
    work = tmp_path / "deep" / "er" / "work"  # the hostile names' ../ stay inside tmp_path, where they are seen
    work.mkdir(parents=True)
    scenario = _hostile_copy(work, scenario_id)
    before = _tree(tmp_path)
    monkeypatch.chdir(work)
    code = cli.main(["run", str(scenario), "--out", "res", "--fmu-dir", str(design_fmus)])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{scenario}: {field} = {value!r}: " in err and "Traceback" not in err
    assert _tree(tmp_path) - before <= {"deep/er/work/res"}  # at most the empty --out folder


def test_a_plain_copy_of_the_same_scenario_runs_inside_out(design_fmus, tmp_path, monkeypatch):
    """The control of the test above: the same command with plain names writes its results, inside res."""
    work = tmp_path / "deep" / "er" / "work"
    work.mkdir(parents=True)
    scenario = _hostile_copy(work, "plainscen")
    scenario.write_text(scenario.read_text(encoding="utf-8").replace("../../../../elsewhere/EVIL", "PI"),
                        encoding="utf-8")
    before = _tree(tmp_path)
    monkeypatch.chdir(work)
    assert cli.main(["run", str(scenario), "--out", "res", "--fmu-dir", str(design_fmus)]) == 0
    new = _tree(tmp_path) - before
    assert "deep/er/work/res/plainscen/controller-PI_amplitude-1.csv" in new
    assert all(p.startswith("deep/er/work/res") for p in new)


def test_the_output_wall_refuses_a_scenario_built_around_the_parser(tmp_path):
    """A Scenario made in code (the API) skips parse_scenario: run_scenario still writes only inside out_dir."""
    out = tmp_path / "out"
    scenario = dataclasses.replace(load_scenario("ch3_2_step"), id="../escaped")
    with pytest.raises(ScenarioError, match="outside the output folder"):
        run_scenario(scenario, tmp_path / "no_fmus_needed", out)
    assert not (tmp_path / "escaped").exists()


def test_inside_follows_dot_dot_and_symbolic_links(tmp_path):
    root = tmp_path / "res"
    root.mkdir()
    assert inside(root, root / "a" / "b.csv") == root / "a" / "b.csv"
    assert inside(root, root / "a" / ".." / "b.csv") == root / "a" / ".." / "b.csv"
    with pytest.raises(ScenarioError, match="outside the output folder"):
        inside(root, root / ".." / "b.csv")
    (tmp_path / "elsewhere").mkdir()
    os.symlink(tmp_path / "elsewhere", root / "link")
    with pytest.raises(ScenarioError, match="outside the output folder"):
        inside(root, root / "link" / "EVIL.png")
