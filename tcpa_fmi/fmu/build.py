"""Build the FMUs of ``fmus/``: the native flavor (:func:`build_native`) and the pythonfmu flavor (:func:`build_fmu`).

Both read the FMU's variable table from :mod:`tcpa_fmi.fmu.interfaces`; the
native build imports neither pythonfmu nor the slave files.

For each FMU source folder ``fmus/<Name>/`` holding the thin slave
``<Name>.py`` and ``readme.md``, :func:`build_fmu`

1. resolves the parameter start values (the FMU's thesis preset, or a
   user preset such as one written by ``tcpa-fmi identify``) and writes them
   to ``parameters.toml``, which the slave reads at instantiation;
2. calls :meth:`pythonfmu.builder.FmuBuilder.build_FMU`, bundling a copy of
   the :mod:`tcpa_fmi` package and ``parameters.toml`` as resources, so the
   FMU runs wherever Python with NumPy and SciPy runs, without tcpa-fmi
   installed.  The copy is renamed ``_tcpa_fmi_<Name>_<hash>`` (its import
   statements and the slave's rewritten to match): FMUs share the host's
   Python interpreter, and pythonfmu puts each FMU's resources on
   ``sys.path``, so a plain ``tcpa_fmi`` would be imported once from the
   first FMU loaded and shadow every later FMU's copy (and break once the
   importer deletes the first FMU's extracted folder);
3. completes the model description (units, output dependencies, see
   :mod:`tcpa_fmi.fmu.model_description`), replaces pythonfmu's ``uuid1()``
   GUID and build time by values derived from the FMU's content
   (:func:`tcpa_fmi.fmu.reproducible.settle_model_description`), writes the zip
   reproducibly and moves the finished FMU into place atomically, so an
   interrupted build never leaves a broken ``.fmu``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import logging
import os
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import tcpa_fmi
from tcpa_fmi.fmu import interfaces, model_description
from tcpa_fmi.fmu.reproducible import settle_model_description, write_zip
from tcpa_fmi.files import toml_table
from tcpa_fmi.fmu.variables import PARAMETERS_FILE, FmuInterface
from tcpa_fmi.presets import load_preset
from tcpa_fmi.errors import TcpaFmiError

logger = logging.getLogger(__name__)


class FmuSourceError(TcpaFmiError, ValueError):
    """An FMU source folder is missing or does not hold a valid slave."""


FLAVORS = ("native", "python")
"""FMU flavors: native C (``<dest>/<Name>.fmu``) and pythonfmu (``<dest>/python/<Name>.fmu``)."""


def fmu_sources(root: Path) -> list[Path]:
    """FMU source folders under ``root`` (``root/<Name>/<Name>.py``), sorted by name."""
    return sorted(p for p in root.iterdir() if p.is_dir() and (p / f"{p.name}.py").is_file())


def flavor_dir(dest: Path, flavor: str) -> Path:
    """Folder of one flavor's FMUs under a build folder: ``dest`` (native) or ``dest/python``."""
    if flavor not in FLAVORS:
        raise ValueError(f"flavor {flavor!r} is not one of {', '.join(FLAVORS)}")
    return Path(dest) if flavor == "native" else Path(dest) / "python"


def build_native(source: Path, dest: Path, preset: str | Path | None = None, fmi_version: int = 2) -> Path:
    """Build the native flavor of ``source`` (FMI 2.0 or 3.0) into ``dest/<Name>.fmu``.

    See :mod:`tcpa_fmi.fmu.native_build`.
    """
    from tcpa_fmi.fmu.native_build import build_native_fmu

    interface = load_interface(Path(source))
    return build_native_fmu(source, dest, interface, resolve_parameters(interface, preset), fmi_version=fmi_version)


def load_interface(source: Path) -> FmuInterface:
    """The variable table of the FMU whose source folder is ``source`` (``fmus/<Name>``).

    Raises
    ------
    FmuSourceError
        If :mod:`tcpa_fmi.fmu.interfaces` has no table for ``<Name>``.
    """
    name = Path(source).resolve().name
    try:
        return interfaces.load(name)
    except interfaces.InterfaceError as error:
        raise FmuSourceError(f"{source}: {error.args[0]}") from None


def load_slave_class(source: Path) -> type:
    """Import the pythonfmu slave class ``<Name>`` from ``source/<Name>.py`` (imports pythonfmu)."""
    from tcpa_fmi.fmu.slave import ModelSlave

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


def resolve_parameters(fmu: FmuInterface | type, preset: str | Path | None = None) -> dict[str, Any]:
    """Parameter start values for a build: the FMU's default preset updated with ``preset``.

    ``fmu`` is the FMU's :class:`~tcpa_fmi.fmu.variables.FmuInterface` (or its
    slave class, which carries the same ``preset`` and ``variables``).  Only
    tables and names the FMU declares are taken from ``preset``; an FMU whose
    table the preset lacks keeps its thesis defaults.
    """
    name, table = fmu.preset
    values = load_preset(name, table)
    if preset is not None:
        from tcpa_fmi.errors import PresetError

        try:
            override = load_preset(preset, table)
        except PresetError:
            override = {}
        declared = {var.name for var in fmu.variables if var.causality == "parameter"}
        values.update({k: v for k, v in override.items() if k in declared})
    return values


_IMPORT = re.compile(r"(?m)^(\s*)(from|import)\s+tcpa_fmi(?=[\s.]|$)")

NOT_BUNDLED = ("orchestration", "fmu_sources", "__pycache__")
"""What an FMU does not carry of the package: the orchestration layer and the FMU sources (in an
installed wheel they are folders of ``tcpa_fmi``), and byte code."""


def _bundled(path: Path, package_dir: Path) -> bool:
    parts = path.relative_to(package_dir).parts
    return path.is_file() and not any(part in NOT_BUNDLED for part in parts)


def bundled_package_name(fmu_name: str, package_dir: Path) -> str:
    """Private name of the package copy inside an FMU: FMU name plus a hash of the sources."""
    digest = hashlib.sha256()
    for path in sorted(package_dir.rglob("*")):
        if _bundled(path, package_dir):
            digest.update(path.relative_to(package_dir).as_posix().encode())
            digest.update(path.read_bytes())
    return f"_tcpa_fmi_{fmu_name}_{digest.hexdigest()[:10]}"


def _rename_imports(text: str, name: str) -> str:
    return _IMPORT.sub(lambda m: f"{m.group(1)}{m.group(2)} {name}", text)


def _copy_package(package_dir: Path, dest: Path, name: str) -> None:
    """Copy the package to ``dest`` with its imports of itself renamed to ``name``."""
    def ignore(folder: str, names: list[str]) -> list[str]:
        top = Path(folder).resolve() == package_dir.resolve()
        return [n for n in names if n == "__pycache__" or (top and n in NOT_BUNDLED)]

    shutil.copytree(package_dir, dest, ignore=ignore)
    for path in dest.rglob("*.py"):
        path.write_text(_rename_imports(path.read_text(encoding="utf-8"), name), encoding="utf-8")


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
    from pythonfmu.builder import FmuBuilder

    source = Path(source).resolve()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    interface = load_interface(source)
    values = resolve_parameters(interface, preset)
    package_dir = Path(tcpa_fmi.__file__).parent
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_build_") as tmp:
        stage = Path(tmp)
        (stage / "src").mkdir()
        bundle = bundled_package_name(source.name, package_dir)
        _copy_package(package_dir, stage / "src" / bundle, bundle)
        script = (source / f"{source.name}.py").read_text(encoding="utf-8")
        (stage / "src" / f"{source.name}.py").write_text(_rename_imports(script, bundle), encoding="utf-8")
        (stage / "src" / PARAMETERS_FILE).write_text(toml_table(interface.preset[1], values), encoding="utf-8")
        docs = stage / "documentation"
        docs.mkdir()
        if (source / "readme.md").is_file():
            shutil.copy2(source / "readme.md", docs / "readme.md")
        raw = FmuBuilder.build_FMU(
            stage / "src" / f"{source.name}.py",
            dest=stage / "out",
            project_files=[stage / "src" / bundle, stage / "src" / PARAMETERS_FILE],
            documentation_folder=docs,
        )
        sys.modules.pop(source.name, None)
        for module in [m for m in sys.modules if m == bundle or m.startswith(bundle + ".")]:
            del sys.modules[module]
        staged = stage / f"{source.name}.fmu"
        with zipfile.ZipFile(raw) as zin:
            entries = {item.filename: zin.read(item.filename) for item in zin.infolist() if not item.is_dir()}
        description = model_description.complete(entries.pop("modelDescription.xml"), interface.variables)
        entries["modelDescription.xml"] = settle_model_description(description, entries)
        write_zip(entries, staged)
        target = dest / f"{source.name}.fmu"
        partial = dest / f".{source.name}.fmu.partial"
        shutil.copy2(staged, partial)
        os.replace(partial, target)
    logger.info("built %s", target)
    return target
