"""Names that become parts of paths, checked before they do.

A scenario file is data that users share and CI runs: its id names the results folder, its axis
labels and case names name the CSVs, its figure names and facet values the PNGs, its extra metric
names the sweep's distribution figures, its components' FMU names the FMUs read and embedded.  A name
read from a file must therefore be one plain file-name component on every platform the results may be
copied to: :func:`check_name` refuses anything else.  :func:`inside` is the second wall, applied where a
result file is written: the final path must resolve inside the output folder.
"""

from __future__ import annotations

import os
import unicodedata
from pathlib import Path

from tcpa_fmi.orchestration.errors import ScenarioError

RESERVED = frozenset({"CON", "PRN", "AUX", "NUL"} | {f"COM{i}" for i in range(1, 10)}
                     | {f"LPT{i}" for i in range(1, 10)})
"""Device names Windows reserves, in any case and with any extension (``nul.txt`` is the device too)."""


def name_problem(name: object) -> str | None:
    """Why ``name`` cannot be one component of a path, or None if it can.

    Refused: a non-string or empty name, a path separator (``/``, ``\\``), ``..``, a colon (a drive
    ``C:`` or an NTFS stream), a control character, a trailing dot or space, and the device names
    Windows reserves (:data:`RESERVED`, in any case, with or without an extension).
    """
    if not isinstance(name, str):
        return f"must be a string, not {type(name).__name__}"
    if not name:
        return "must not be empty"
    if "/" in name or "\\" in name:
        return "must not contain a path separator (/ or \\)"
    if ".." in name:
        return "must not contain '..'"
    if ":" in name:
        return "must not contain ':' (a drive or stream name)"
    if any(unicodedata.category(c) == "Cc" for c in name):
        return "must not contain control characters"
    if name[-1] in ". ":
        return "must not end with a dot or a space"
    if name.split(".")[0].rstrip(" ").upper() in RESERVED:
        return f"is a device name Windows reserves ({', '.join(sorted(RESERVED))})"
    return None


def check_name(name: object, path: str | os.PathLike, field: str) -> str:
    """``name``, if it can be one component of a path (:func:`name_problem`).

    Parameters
    ----------
    name : str
        The name as read.
    path : str or path-like
        The file (or option, ``--vary``) it was read from, for the message.
    field : str
        The field that holds it (``id``, ``axes.amplitude``, ``components.plant.fmu``).

    Returns
    -------
    str
        ``name`` unchanged.

    Raises
    ------
    ScenarioError
        Naming ``path``, ``field`` and ``name``: ``FILE: id = '../../evil': must not contain a path separator``.
    """
    problem = name_problem(name)
    if problem is not None:
        raise ScenarioError(path, field, name, f"a name that becomes part of a file path {problem}")
    return name


def inside(root: str | os.PathLike, path: str | os.PathLike) -> Path:
    """``path``, if it resolves (symbolic links and ``..`` followed) inside the folder ``root``.

    Parameters
    ----------
    root : path-like
        The output folder (``--out``).
    path : path-like
        A file to be written below it.

    Returns
    -------
    Path
        ``path`` unchanged (as a Path).

    Raises
    ------
    ScenarioError
        If ``path`` resolves outside ``root``.
    """
    root_resolved = Path(root).resolve()
    resolved = Path(path).resolve()
    if not resolved.is_relative_to(root_resolved):
        raise ScenarioError(root, "output path", str(path), f"resolves to {resolved}, outside the output folder "
                            f"{root_resolved}")
    return Path(path)
