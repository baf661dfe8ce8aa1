"""The README's two quickstart commands stay true, and CI runs the README's test command."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario

REPO = Path(__file__).resolve().parents[1]


def quickstart_commands() -> list[str]:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## Quickstart", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    return [line for line in block.splitlines() if line.strip()]


def test_quickstart_is_two_commands_install_and_main_job_then_tests():
    install_and_run, tests = quickstart_commands()
    assert install_and_run == 'pip install -e ".[test]" && tcpa-fmi reproduce'
    assert tests == "python -m pytest"


def test_ci_runs_the_readme_test_command():
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    commands = [line.strip() for line in ci if line.strip() and not line.strip().startswith("#")]
    install = next(i for i, line in enumerate(commands)
                   if re.search(r'pip install --quiet -e "\.\[(\w+,)*test(,\w+)*\]"', line))
    assert quickstart_commands()[1] in commands[install + 1:]


def test_ci_builds_the_docs_with_warnings_as_errors_after_the_tests():
    """`.ci/run` installs the docs tools with the test extras and builds docs/ after the README's test command."""
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    commands = [line.strip() for line in ci if line.strip() and not line.strip().startswith("#")]
    assert any('pip install --quiet -e ".[test,docs]"' in line for line in commands)
    build = next(i for i, line in enumerate(commands) if line.startswith("python -m sphinx "))
    assert {"-W", "--keep-going", "docs"} <= set(commands[build].split())
    assert commands.index(quickstart_commands()[1]) < build


def main_job() -> list[str]:
    """The quickstart's main job as arguments: ``["tcpa-fmi", "reproduce"]``."""
    return shlex.split(quickstart_commands()[0].split("&&")[1].strip())


class BuildCalled(Exception):
    """Raised by the stand-in build step, with the folder it was asked to build into."""


def test_main_job_builds_the_fmus_into_its_fmu_dir_before_running(monkeypatch, tmp_path):
    """The main job's first step is the build of every FMU (the one the ``fmu_build`` fixture runs)."""
    from tcpa_fmi.orchestration import api, builds
    from tcpa_fmi.orchestration.cli import main

    def build_all(dest, *args, **kwargs):
        raise BuildCalled(dest)

    monkeypatch.setattr(builds, "build_all", build_all)
    monkeypatch.setattr(api, "run_scenarios", lambda *a, **k: pytest.fail("ran before building"))
    with pytest.raises(BuildCalled) as built:
        main([*main_job()[1:], "--out", str(tmp_path / "results"), "--fmu-dir", str(tmp_path / "fmus")])
    assert built.value.args == (tmp_path / "fmus",)


def test_main_job_builds_runs_every_scenario_and_writes_the_report(fmu_build, tmp_path):
    """The quickstart's main job, `tcpa-fmi reproduce`, run as the console script: every scenario and the report,
    on the FMUs its build step built (the shared ``fmu_build``, so the suite builds them once)."""
    script = Path(sys.executable).with_name(main_job()[0])
    scenarios = available_scenarios()
    args = main_job()[1:] + ["--no-build", "--out", str(tmp_path / "results"), "--fmu-dir", str(fmu_build)]
    for name in ("TcpaPlant", "Reference", "PiController"):
        assert (fmu_build / f"{name}.fmu").is_file()             # native
        assert (fmu_build / "python" / f"{name}.fmu").is_file()  # pythonfmu
    done = subprocess.run([str(script), *args], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    report = (tmp_path / "results" / "report.md").read_text(encoding="utf-8")
    assert "| metric | thesis claim | this run | agrees? |" in report
    for scenario in scenarios:
        assert f"## {scenario}:" in report
        folder = tmp_path / "results" / scenario
        entries = json.loads((folder / "metrics.json").read_text())
        if load_scenario(scenario).fra is not None:  # one table of gains and phases, not a time series per case
            assert entries and (folder / "fra.csv").is_file()
        else:
            assert entries and all((folder / f"{e['case']}.csv").is_file() for e in entries)
        assert list((tmp_path / "results" / scenario).glob("*.png"))
    assert "**no**" not in report, "a thesis claim was not reproduced"
