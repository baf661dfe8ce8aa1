"""What ``tcpa-fmi design`` writes: the controller preset, ``design.json``, ``design.md`` and figures.

Every file is written atomically (:func:`tcpa_fmi.files.write_atomic`), so an interrupted or failed design never leaves a
half-written file; nothing is written before the design has been verified.

The preset holds the controller FMU's table (``[pi]``, ``[dob]``, ``[imc]`` or
``[pid2dof]``), each value with its source, and a ``[design]`` table: the
method, the command, the kind and FMU, ``[design.targets]`` (the targets as
given), ``[design.plant]`` (the plant coefficients the design was made for,
which ``run``, ``sweep`` and ``export-fmu`` compare with the plant of a run)
with ``--robust``, ``[design.validation]`` (the training set, the validation draw, and per target
``[design.validation.TARGET]``: passed, count, pass rate, Clopper-Pearson lower bound, worst metric and
``worst_plant``) and, with ``--best-effort``, ``failed`` (the targets not met).
"""

from __future__ import annotations

import math
from typing import Any

from tcpa_fmi.files import toml_table, write_atomic

__all__ = ["preset_text", "write_atomic", "plain_json"]


def preset_text(table: str, params: dict[str, Any], sources: dict[str, str], design: dict[str, Any],
                header: str) -> str:
    """TOML text of a controller preset with its ``[design]`` table (see the module docstring)."""
    text = "".join(f"# {line}\n" for line in header.splitlines()) + "\n" + toml_table(table, params, sources)
    return text + _tables("design", design)


def _tables(name: str, values: dict[str, Any]) -> str:
    """``[name]`` with the plain values, then a sub-table ``[name.key]`` per dict value, recursively."""
    text = "\n" + toml_table(name, {k: v for k, v in values.items() if not isinstance(v, dict)})
    for key, sub in values.items():
        if isinstance(sub, dict):
            text += _tables(f"{name}.{key}", sub)
    return text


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
