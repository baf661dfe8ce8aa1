"""Run code of another checkout (a benchmark's ``--baseline DIR``) in its own environment.

A checkout with the one-package layout (``orchestration/`` installed as ``tcpa_fmi.orchestration`` by
its ``pyproject.toml``) does not import from a bare ``PYTHONPATH``: it is installed, editable and without
dependencies, into a private venv made once under ``DIR/.benchmark-venv`` whose ``.pth`` line reaches the
running environment's site-packages for the dependencies (a ``.pth`` line only appends a folder to
``sys.path``; the running environment's own editable install of this tree stays out).  An older checkout,
whose ``orchestration`` is a top-level package, runs from ``PYTHONPATH=DIR``.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import sysconfig
from pathlib import Path
from types import ModuleType


def one_package(checkout: Path) -> bool:
    """Whether ``checkout`` installs its orchestration as ``tcpa_fmi.orchestration``."""
    return '"tcpa_fmi.orchestration" = "orchestration"' in (checkout / "pyproject.toml").read_text(encoding="utf-8")


def environment(checkout: Path) -> tuple[str, dict[str, str]]:
    """The Python interpreter and environment under which imports resolve to ``checkout``."""
    checkout = checkout.resolve()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if not one_package(checkout):
        return sys.executable, {**env, "PYTHONPATH": str(checkout)}
    venv = checkout / ".benchmark-venv"
    python = venv / "bin" / "python"
    if not python.is_file():
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
        purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 capture_output=True, text=True, check=True).stdout.strip()
        Path(purelib, "_benchmark_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
        subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
                        "--no-build-isolation", "-e", str(checkout)], check=True)
    return str(python), env


def cli(checkout: Path) -> tuple[list[str], dict[str, str]]:
    """The command line (``python -m ...``) of ``checkout``'s ``tcpa-fmi``, and its environment."""
    python, env = environment(checkout)
    return [python, "-m", "tcpa_fmi" if one_package(checkout) else "orchestration"], env


def orchestration(submodule: str = "") -> ModuleType:
    """The orchestration package (or ``submodule`` of it) of the tree the imports resolve to, either layout."""
    import tcpa_fmi

    tree = Path(tcpa_fmi.__file__).resolve().parents[1]
    root = "tcpa_fmi.orchestration" if one_package(tree) else "orchestration"
    return importlib.import_module(f"{root}.{submodule}" if submodule else root)
