"""Thesis parameter sets as TOML data files.

Each file ``<name>.toml`` holds one table per component kind (``[plant]``,
``[pi]`` ...).  A value is either a plain number / Boolean / string or an inline
table ``{ value = ..., source = "eq. 12" }`` that records where it comes from.
:func:`load_preset` returns the plain values of a table; :func:`preset_sources` the sources;
:func:`read_preset` the whole file.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from tcpa_fmi.errors import PresetError


def available_presets() -> list[str]:
    """Names of the presets shipped with the package (file stems)."""
    folder = resources.files(__name__)
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def read_preset(name_or_path: str | Path) -> tuple[str, dict[str, Any]]:
    """A preset's whole content, every table with its values as written (plain or ``{ value, source }``).

    Parameters
    ----------
    name_or_path : str or Path
        A shipped preset name (``"ch3_2"``) or the path of a preset ``.toml`` file.

    Returns
    -------
    label : str
        The file as messages name it (the path, or ``<name>.toml`` for a shipped preset).
    data : dict
        Table name -> {parameter -> value or inline table}; the top level as parsed.

    Raises
    ------
    PresetError
        If the preset does not exist or is not valid TOML.
    """
    path = Path(name_or_path)
    if path.suffix == ".toml" and path.exists():
        label, text = str(path), path.read_text(encoding="utf-8")
    else:
        resource = resources.files(__name__).joinpath(f"{name_or_path}.toml")
        if not resource.is_file():
            raise PresetError(
                f"preset {str(name_or_path)!r} not found: neither a .toml file nor one of "
                f"{', '.join(available_presets())}"
            )
        label, text = f"{name_or_path}.toml", resource.read_text(encoding="utf-8")
    try:
        return label, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PresetError(f"{label}: not valid TOML: {exc}") from exc


def load_preset(name_or_path: str | Path, table: str) -> dict[str, Any]:
    """Plain parameter values of one table of a preset.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped preset name (``"ch3_2"``) or the path of a preset ``.toml`` file
        (for example one written by ``tcpa-fmi identify``).
    table : str
        Component table to read, e.g. ``"plant"`` or ``"pi"``.

    Returns
    -------
    dict
        Parameter name -> value, sources stripped.

    Raises
    ------
    PresetError
        If the preset or the table does not exist, or a value is malformed.
    """
    label, data = read_preset(name_or_path)
    if table not in data or not isinstance(data[table], dict):
        raise PresetError(f"{label}: no table [{table}] (has: {', '.join(sorted(data)) or 'none'})")
    values = {}
    for key, entry in data[table].items():
        if isinstance(entry, dict):
            if "value" not in entry:
                raise PresetError(f"{label}: [{table}].{key} is a table without 'value'")
            values[key] = entry["value"]
        else:
            values[key] = entry
    return values


def preset_sources(name_or_path: str | Path, table: str) -> dict[str, str]:
    """Where each value of a preset table comes from (empty string if unstated)."""
    label, data = read_preset(name_or_path)
    if table not in data:
        raise PresetError(f"{label}: no table [{table}]")
    return {
        key: entry.get("source", "") if isinstance(entry, dict) else ""
        for key, entry in data[table].items()
    }
