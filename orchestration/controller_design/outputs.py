"""What ``tcpa-fmi design`` writes: the controller preset, ``design.json``, ``design.md`` and figures.

Every file is written atomically (a temporary file in the target folder, then
:func:`os.replace`), so an interrupted or failed design never leaves a
half-written file; nothing is written before the design has been verified.

The preset holds the controller FMU's table (``[pi]``, ``[dob]``, ``[imc]`` or
``[pid2dof]``), each value with its source, and a ``[design]`` table: the
method, the command, the kind and FMU, ``[design.targets]`` (the targets as
given), ``[design.plant]`` (the plant coefficients the design was made for,
which ``run``, ``sweep`` and ``export-fmu`` compare with the plant of a run)
and, with ``--best-effort``, ``failed`` (the targets not met).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any


def toml_value(value: Any) -> str:
    """A TOML literal for a bool, number, string or list of them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(str(value))


def preset_text(table: str, params: dict[str, Any], sources: dict[str, str], design: dict[str, Any],
                header: str) -> str:
    """TOML text of a controller preset with its ``[design]`` table (see the module docstring)."""
    lines = [f"# {line}" for line in header.splitlines()] + ["", f"[{table}]"]
    for key, value in params.items():
        lines.append(f"{_key(key)} = {{ value = {toml_value(value)}, source = {json.dumps(sources.get(key, ''))} }}")
    lines += ["", "[design]"]
    nested = {k: v for k, v in design.items() if isinstance(v, dict)}
    for key, value in design.items():
        if not isinstance(value, dict):
            lines.append(f"{_key(key)} = {toml_value(value)}")
    for name, table_values in nested.items():
        lines += ["", f"[design.{name}]"]
        lines += [f"{_key(k)} = {toml_value(v)}" for k, v in table_values.items()]
    return "\n".join(lines) + "\n"


def _key(key: str) -> str:
    return key if key.replace("_", "").isalnum() else json.dumps(key)


def write_atomic(path: Path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and :func:`os.replace`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data.encode("utf-8") if isinstance(data, str) else data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def plain_json(value: Any) -> Any:
    """``value`` with non-finite floats as strings ("inf", "nan"), so the JSON is standard."""
    if isinstance(value, dict):
        return {str(k): plain_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_json(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if hasattr(value, "item") and hasattr(value, "dtype"):
        return plain_json(value.item())
    return value
