"""One error root: every exception class of tcpa-fmi derives from TcpaFmiError and keeps its built-in base; the
CLI maps the root once, so each reaches the user as its message and exit code, with no traceback."""

from __future__ import annotations

import ast
import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tcpa_fmi.errors import EXIT_BAD_INPUT, EXIT_FAILED, TcpaFmiError
from tcpa_fmi.orchestration import api, cli

REPO = Path(__file__).resolve().parents[2]
PACKAGES = {"tcpa_fmi": REPO / "tcpa_fmi", "tcpa_fmi.orchestration": REPO / "orchestration"}

FAILED = {"SimulationError", "NativeLoopBuildError", "InfeasibleTargetError", "CompilerError", "SrivcError",
          "DeployBuildError", "EmulatorError", "ImageBuildError", "PilError", "BoardTimeoutError", "BadFrameError",
          "TargetResetError", "BoardClosedError", "RealtimeError"}
"""The errors of work that failed (exit 1); every other one is bad input (exit 2)."""


def _error_classes() -> list[tuple[str, str]]:
    """(module, class name) of every ``class ...Error`` in the two layers' sources."""
    found = []
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            if "__pycache__" in path.parts or (package == "tcpa_fmi" and "orchestration" in path.parts):
                continue
            parts = path.relative_to(folder).with_suffix("").parts
            module = ".".join((package, *parts[:-1])) if parts[-1] == "__init__" else ".".join((package, *parts))
            for node in ast.parse(path.read_text(encoding="utf-8")).body:
                if isinstance(node, ast.ClassDef) and node.name.endswith("Error"):
                    found.append((module, node.name))
    return found


ERRORS = [e for e in _error_classes() if e[1] != "TcpaFmiError"]


def test_the_scan_finds_the_errors_of_both_layers():
    names = {name for _, name in ERRORS}
    assert {"ScenarioError", "SimulationError", "CompilerError", "FmuSourceError", "SourceDateEpochError",
            "IdentificationDataError", "InfeasibleTargetError", "BuildOptionError", "PresetError"} <= names
    assert len(ERRORS) >= 24


@pytest.mark.parametrize("module, name", ERRORS, ids=[name for _, name in ERRORS])
def test_each_error_derives_from_the_root_and_keeps_its_builtin(module, name):
    cls = getattr(importlib.import_module(module), name)
    assert issubclass(cls, TcpaFmiError)
    builtins = [c for c in cls.__mro__ if c.__module__ == "builtins" and c not in (Exception, BaseException, object)]
    assert builtins, f"{name} has no built-in base besides Exception"
    assert cls.exit_code == (EXIT_FAILED if name in FAILED else EXIT_BAD_INPUT)


def _instance(cls: type) -> TcpaFmiError:
    """An instance of ``cls`` whose message names a file, a field and a value."""
    from tcpa_fmi.errors import ParameterError
    from tcpa_fmi.orchestration.controller_design.api import InfeasibleTargetError
    from tcpa_fmi.orchestration.errors import OverrideError, ScenarioError

    if issubclass(cls, OverrideError):
        return cls("controller.Kp", "abc", "'abc' is not a Real (PiController.Kp)")
    if issubclass(cls, ScenarioError):
        return cls(Path("some.toml"), "field", 1.5, "is wrong") if cls.__init__ is ScenarioError.__init__ \
            else cls("--option", 1.5, "is wrong")
    if issubclass(cls, ParameterError):
        return cls(["Kp = -1.0: must be > 0"])
    if issubclass(cls, InfeasibleTargetError):
        from types import SimpleNamespace

        return cls([SimpleNamespace(name="overshoot_pct", target=5.0, measured=7.25, note="")], None)
    from tcpa_fmi.orchestration.ssp_in import SspError

    if issubclass(cls, SspError):
        return cls("system.ssp", "SystemStructure.ssd", "ssd:Connector[2]", "kind = 'sideways' is not a kind")
    return cls("some.toml: field = 1.5: is wrong")


@pytest.mark.parametrize("module, name", ERRORS, ids=[name for _, name in ERRORS])
def test_each_error_reaches_the_user_as_its_message_and_exit_code(module, name, monkeypatch, capsys):
    cls = getattr(importlib.import_module(module), name)
    error = _instance(cls)

    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(api, "listing", fail)
    assert cli.main(["list"]) == cls.exit_code
    err = capsys.readouterr().err
    kind = "error" if cls.exit_code == EXIT_BAD_INPUT else "failed"
    assert err == f"tcpa-fmi: {kind}: {error}\n"
    assert "Traceback" not in err


def _console(*args: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tcpa_fmi", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **env}, cwd=REPO)


def test_a_bad_source_date_epoch_exits_2_naming_it(tmp_path):
    """The pythonfmu build dates its zip entries itself (the native one leaves SOURCE_DATE_EPOCH to zig, which
    refuses it too: a CompilerError with zig's message)."""
    done = _console("build", "Reference", "--flavor", "python", "--fmi", "2", "--dest", str(tmp_path),
                    SOURCE_DATE_EPOCH="yesterday")
    assert done.returncode == 2, done.stderr
    assert "SOURCE_DATE_EPOCH" in done.stderr and "yesterday" in done.stderr
    assert "Traceback" not in done.stderr
    assert not list(tmp_path.rglob("*.fmu"))


def test_a_failing_compiler_exits_1_with_its_output(tmp_path, monkeypatch, capsys):
    from tcpa_fmi.fmu import native_build

    def broken(*args, **kwargs):
        raise native_build.CompilerError("zig cc -target x86_64-linux-gnu failed: model.c:1:1: error: expected ';'")

    monkeypatch.setattr(native_build, "build_native_fmu", broken)
    assert cli.main(["build", "Reference", "--flavor", "native", "--fmi", "2", "--dest", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "tcpa-fmi: failed: zig cc -target x86_64-linux-gnu failed: model.c:1:1: error: expected ';'" in err
    assert "Traceback" not in err


def test_pythonfmu_as_fmi3_exits_2(tmp_path):
    done = _console("build", "--flavor", "python", "--fmi", "3", "--dest", str(tmp_path))
    assert done.returncode == 2 and "the pythonfmu flavor is FMI 2.0 only" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_missing_fmu_source_exits_2(tmp_path):
    done = _console("build", "NoSuchFmu", "--dest", str(tmp_path))
    assert done.returncode == 2 and "no FMU source named NoSuchFmu" in done.stderr
    assert "Traceback" not in done.stderr
