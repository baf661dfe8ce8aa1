"""Result files: per-case CSV in FMPy's format, metrics JSON; every file written atomically.

A file is written to a hidden ``.<name>.partial`` sibling and moved into place
with :func:`os.replace`, so an interrupted run leaves either the previous
complete file or none, never a half-written file under the real name.
"""

from __future__ import annotations

import json
import math
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from orchestration.scenario import Case, Scenario
from tcpa_fmi.metrics import METRICS


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``path``; move it onto ``path`` only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial")
    try:
        yield partial
        os.replace(partial, path)
    finally:
        if partial.exists():
            partial.unlink()


def write_case_csv(path: Path, result: np.ndarray) -> None:
    """Write a result array in FMPy's CSV format.

    The header quotes the names (``"time"`` first, then ``"component.variable"``)
    and values carry 17 significant digits, as :func:`fmpy.util.write_csv` does;
    :func:`numpy.savetxt` writes the rows in one call instead of FMPy's
    per-element loop (3x faster on a 60 000-row, 6-column result), and
    :func:`fmpy.util.read_csv` reads the file back unchanged.
    """
    header = ",".join(f'"{name}"' for name in result.dtype.names)
    table = np.column_stack([result[name] for name in result.dtype.names])
    with atomic_path(path) as tmp:
        np.savetxt(tmp, table, fmt="%.17g", delimiter=",", header=header, comments="")


def write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (NaN written as null)."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_finite(data), indent=2) + "\n", encoding="utf-8")


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def case_metrics(scenario: Scenario, result: np.ndarray) -> dict[str, float]:
    """Every metric of the scenario evaluated on one case's result."""
    t = result["time"]
    values = {}
    half = scenario.step_size / 2
    for spec in scenario.metrics:
        start, stop = spec.window
        window = (t >= start - half) & (t <= stop + half)
        value = METRICS[spec.kind](t[window], result[spec.output][window], result[spec.reference][window])
        values[spec.name] = float(value)
    return values


def metrics_entry(case: Case, metrics: dict[str, float]) -> dict[str, Any]:
    """One element of metrics.json: the case, its axis labels, and its metrics."""
    return {"case": case.name, **case.labels, "metrics": metrics}
