"""Writing files: the one atomic writer and the one TOML writer of tcpa-fmi.

Both layers write through this module: the model layer (identified presets, the FMUs' start-value
tables) and the orchestration (results, reports, figures, controller presets, FMUs and SSPs).

**Atomic.** :func:`atomic_path` yields a hidden temporary sibling ``.<name>.<random>.partial`` of the
target in the same folder and moves it onto the target with :func:`os.replace` only if the block
succeeds, so an interrupted or failed write never leaves a half-written file and a reader sees the old
file or the new one, never a mixture.  :func:`write_atomic` writes text or bytes that way, flushed to
disk first.

**TOML.** :func:`toml_value` gives the literal of a Boolean, number, string or list of them (strings
as TOML basic strings produced by :func:`json.dumps`, whose escapes are all valid TOML);
:func:`toml_key` a bare or quoted key; :func:`toml_table` a ``[table]`` of ``key = literal`` lines,
each value either plain or, with a source, the inline table ``{ value = ..., source = "..." }`` the
presets use (``tcpa_fmi/presets/*.toml``).  The text loads with :mod:`tomllib` to the same values.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Mapping

__all__ = ["atomic_path", "write_atomic", "toml_value", "toml_key", "toml_table"]


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``path`` to write; move it onto ``path`` only if the block succeeds.

    The folder of ``path`` is created if missing.  On any exception (KeyboardInterrupt included) the
    temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or Path
        The file to write.

    Yields
    ------
    Path
        ``.<name>.<random>.partial`` in the folder of ``path`` (an empty file: write or overwrite it).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    os.close(fd)
    partial = Path(name)
    try:
        yield partial
        os.replace(partial, path)
    finally:
        if partial.exists():
            partial.unlink()


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` atomically, flushed to disk before the move.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    with atomic_path(path) as partial, open(partial, "wb") as handle:
        handle.write(data.encode("utf-8") if isinstance(data, str) else data)
        handle.flush()
        os.fsync(handle.fileno())
    return path


def toml_value(value: Any) -> str:
    """The TOML literal of a Boolean, integer, float (``nan`` and ``inf`` included), string or list of them.

    Floats are written with :func:`repr` (the shortest text that reads back to the same float);
    anything else is written as the string of its :class:`str`.  NumPy scalars are written as the
    Python numbers they hold.
    """
    if hasattr(value, "item") and hasattr(value, "dtype") and getattr(value, "ndim", 1) == 0:
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(float(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(str(value))


def toml_key(key: str) -> str:
    """``key`` bare when it is letters, digits and underscores, else quoted."""
    return key if key and key.replace("_", "").isalnum() and key.isascii() else json.dumps(key)


def toml_table(table: str, values: Mapping[str, Any], sources: Mapping[str, str] | None = None) -> str:
    """TOML text of one table: ``[table]`` then one ``key = literal`` line per value.

    Parameters
    ----------
    table : str
        Table name, dotted for a sub-table (``design.targets``).
    values : mapping
        Key -> value (:func:`toml_value`).
    sources : mapping, optional
        With it, every value is written as ``{ value = ..., source = "..." }``, the source being
        ``sources.get(key, "")``.

    Returns
    -------
    str
        The lines, each ending in a newline.
    """
    lines = [f"[{table}]"]
    for key, value in values.items():
        literal = toml_value(value)
        if sources is not None:
            literal = f"{{ value = {literal}, source = {json.dumps(sources.get(key, ''))} }}"
        lines.append(f"{toml_key(key)} = {literal}")
    return "\n".join(lines) + "\n"
