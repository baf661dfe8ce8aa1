"""The two layers under one import name: the model layer never imports the orchestration layer, and
``import tcpa_fmi`` stays cheap (the commands load on first use)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.imports import imported_modules

REPO = Path(__file__).resolve().parents[2]
FRONT_DOOR = ("__init__.py", "__main__.py")  # the lazy API and ``python -m tcpa_fmi`` name the orchestration
MODEL_LAYER = sorted(p for p in (REPO / "tcpa_fmi").rglob("*.py")
                     if "__pycache__" not in p.parts and p.relative_to(REPO / "tcpa_fmi").as_posix() not in FRONT_DOOR)


@pytest.mark.parametrize("path", MODEL_LAYER, ids=[p.relative_to(REPO).as_posix() for p in MODEL_LAYER])
def test_model_layer_module_imports_nothing_of_the_orchestration_layer(path):
    assert sorted(m for m in imported_modules(path)
                  if m.startswith("tcpa_fmi.orchestration") or m.split(".")[0] == "orchestration") == []


def test_import_tcpa_fmi_loads_neither_the_orchestration_nor_fmpy_nor_numpy():
    code = ("import sys, tcpa_fmi; print(sorted(m for m in sys.modules "
            "if m.startswith(('tcpa_fmi.orchestration', 'fmpy', 'numpy', 'scipy', 'dask'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"


def test_the_commands_are_attributes_of_the_package_loaded_on_first_use():
    code = ("import tcpa_fmi; print(all(getattr(tcpa_fmi, n).__module__ == f'tcpa_fmi.orchestration.{m}' "
            "for n, m in tcpa_fmi.API.items()))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "True"
