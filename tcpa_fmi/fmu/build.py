"""Build the FMUs of ``fmus/`` with pythonfmu.

For each FMU source folder ``fmus/<Name>/`` holding the thin slave
``<Name>.py`` and ``readme.md``, :func:`build_fmu`

1. resolves the parameter start values (the slave's thesis preset, or a
   user preset such as one written by ``tcpa-fmi identify``) and writes them
   to ``parameters.toml``, which the slave reads at instantiation;
2. calls :meth:`pythonfmu.builder.FmuBuilder.build_FMU`, bundling the
   :mod:`tcpa_fmi` package and ``parameters.toml`` as resources, so the FMU
   runs wherever Python with NumPy and SciPy runs, without tcpa-fmi installed;
3. completes the model description (units, output dependencies, see
   :mod:`tcpa_fmi.fmu.model_description`) and moves the finished FMU into
   place atomically, so an interrupted build never leaves a broken ``.fmu``.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Any

from pythonfmu.builder import FmuBuilder

import tcpa_fmi
from tcpa_fmi.fmu import model_description
from tcpa_fmi.fmu.slave import PARAMETERS_FILE, ModelSlave
from tcpa_fmi.presets import load_preset

logger = logging.getLogger(__name__)


class FmuSourceError(ValueError):
    """An FMU source folder is missing or does not hold a valid slave."""


def fmu_sources(root: Path) -> list[Path]:
    """FMU source folders under ``root`` (``root/<Name>/<Name>.py``), sorted by name."""
    return sorted(p for p in root.iterdir() if p.is_dir() and (p / f"{p.name}.py").is_file())


def load_slave_class(source: Path) -> type[ModelSlave]:
    """Import the slave class ``<Name>`` from ``source/<Name>.py``."""
    script = source / f"{source.name}.py"
    if not script.is_file():
        raise FmuSourceError(f"{source}: no slave script {script.name}")
    spec = importlib.util.spec_from_file_location(f"_tcpa_fmi_slave_{source.name}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    cls = getattr(module, source.name, None)
    if not (isinstance(cls, type) and issubclass(cls, ModelSlave)):
        raise FmuSourceError(f"{script}: no ModelSlave subclass named {source.name}")
    return cls


def resolve_parameters(slave: type[ModelSlave], preset: str | Path | None = None) -> dict[str, Any]:
    """Parameter start values for a build: the slave's default preset updated with ``preset``.

    Only tables and names the slave declares are taken from ``preset``; an
    FMU whose table the preset lacks keeps its thesis defaults.
    """
    name, table = slave.preset
    values = load_preset(name, table)
    if preset is not None:
        from tcpa_fmi.errors import PresetError

        try:
            override = load_preset(preset, table)
        except PresetError:
            override = {}
        declared = {var.name for var in slave.variables if var.causality == "parameter"}
        values.update({k: v for k, v in override.items() if k in declared})
    return values


def _toml_table(table: str, values: dict[str, Any]) -> str:
    lines = [f"[{table}]"]
    for key, value in values.items():
        if isinstance(value, bool):
            literal = "true" if value else "false"
        elif isinstance(value, str):
            literal = '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
        else:
            literal = repr(value)
        lines.append(f"{key} = {literal}")
    return "\n".join(lines) + "\n"


def build_fmu(source: Path, dest: Path, preset: str | Path | None = None) -> Path:
    """Build ``source`` (an ``fmus/<Name>`` folder) into ``dest/<Name>.fmu``.

    Parameters
    ----------
    source : Path
        FMU source folder.
    dest : Path
        Output folder, created if missing.
    preset : str or Path, optional
        Preset whose matching table overrides the thesis start values.

    Returns
    -------
    Path
        The built FMU.
    """
    source = Path(source).resolve()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    slave = load_slave_class(source)
    values = resolve_parameters(slave, preset)
    package_dir = Path(tcpa_fmi.__file__).parent
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_build_") as tmp:
        stage = Path(tmp)
        (stage / "src").mkdir()
        shutil.copy2(source / f"{source.name}.py", stage / "src")
        (stage / "src" / PARAMETERS_FILE).write_text(_toml_table(slave.preset[1], values), encoding="utf-8")
        docs = stage / "documentation"
        docs.mkdir()
        if (source / "readme.md").is_file():
            shutil.copy2(source / "readme.md", docs / "readme.md")
        raw = FmuBuilder.build_FMU(
            stage / "src" / f"{source.name}.py",
            dest=stage / "out",
            project_files=[package_dir, stage / "src" / PARAMETERS_FILE],
            documentation_folder=docs,
        )
        sys.modules.pop(source.name, None)
        staged = stage / f"{source.name}.fmu"
        with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = model_description.complete(data, slave.variables)
                zout.writestr(item, data)
        target = dest / f"{source.name}.fmu"
        partial = dest / f".{source.name}.fmu.partial"
        shutil.copy2(staged, partial)
        os.replace(partial, target)
    logger.info("built %s", target)
    return target
