"""Result files: per-case CSV in FMPy's format, metrics JSON; every file written atomically.

A file is written to a hidden ``.<name>.<random>.partial`` sibling and moved into place
(:func:`tcpa_fmi.files.atomic_path`), so an interrupted run leaves either the previous
complete file or none, never a half-written file under the real name.
"""

from __future__ import annotations

import ctypes
import functools
import json
import logging
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np

from tcpa_fmi.files import atomic_path
from tcpa_fmi.orchestration.scenario import Case, Scenario
from tcpa_fmi.metrics import METRICS

logger = logging.getLogger(__name__)


ROWS_PER_CHUNK = 16384
"""Rows formatted per call of the C writer (a buffer of at most ROWS_PER_CHUNK x width x 32 bytes)."""


@functools.cache
def _c_writer() -> Callable[..., int] | None:
    """``csv_format_rows`` of the loop library (orchestration/core/csv_rows.c), or None if it cannot be built."""
    from tcpa_fmi.orchestration.native_loop import NativeLoopBuildError, load_library

    try:
        library = load_library()
    except NativeLoopBuildError as error:
        logger.info("results written with numpy.savetxt: %s", error)
        return None
    format_rows = library.csv_format_rows
    format_rows.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
    format_rows.restype = ctypes.c_size_t
    return format_rows


def write_case_csv(path: Path, result: np.ndarray) -> None:
    """Write a result array in FMPy's CSV format.

    The header quotes the names (``"time"`` first, then ``"component.variable"``)
    and values carry 17 significant digits (``%.17g``), as :func:`fmpy.util.write_csv`
    does; :func:`fmpy.util.read_csv` reads the file back unchanged.  The rows are
    formatted by ``csv_format_rows`` of the loop library (a C writer, about 8x
    :func:`numpy.savetxt`), whose bytes equal :func:`numpy.savetxt`'s with
    ``fmt="%.17g"`` (:func:`write_case_csv_savetxt`, used where the library
    cannot be built, and the reference of the tests).
    """
    format_rows = _c_writer()
    if format_rows is None:
        write_case_csv_savetxt(path, result)
        return
    table = _table(result)
    n_rows, width = table.shape
    buffer = ctypes.create_string_buffer(min(n_rows, ROWS_PER_CHUNK) * width * CSV_VALUE_BYTES or 1)
    view = memoryview(buffer).cast("B")
    with atomic_path(path) as tmp, open(tmp, "wb") as out:
        out.write(_header(result).encode() + b"\n")
        for start in range(0, n_rows, ROWS_PER_CHUNK):
            rows = table[start:start + ROWS_PER_CHUNK]
            written = format_rows(rows.ctypes.data, len(rows), width, buffer, len(buffer))
            out.write(view[:written])


def write_case_csv_savetxt(path: Path, result: np.ndarray) -> None:
    """:func:`write_case_csv` through :func:`numpy.savetxt` (the writer before the C one, same bytes)."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, _table(result), fmt="%.17g", delimiter=",", header=_header(result), comments="")


CSV_VALUE_BYTES = 32
"""Bytes of one formatted value with its separator at most (``CSV_VALUE_BYTES`` of csv_rows.h)."""


def _header(result: np.ndarray) -> str:
    return ",".join(f'"{name}"' for name in result.dtype.names)


def _table(result: np.ndarray) -> np.ndarray:
    """The columns of a structured result side by side: a C-contiguous float64 array (rows x columns)."""
    return np.ascontiguousarray(np.column_stack([result[name] for name in result.dtype.names]), dtype=np.float64)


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


def write_scenario_results(scenario: Scenario, cases: list[Case], results: dict[str, np.ndarray], out: Path,
                           whole_horizon: bool = True, figures: bool = True) -> tuple[Path, list[Path]]:
    """Write the results of ``cases`` as ``tcpa-fmi run`` lays them out: ``out/<id>/<case>.csv``, then (over
    the whole horizon only: the metrics' windows need it) ``metrics.json`` and the figures.

    Parameters
    ----------
    scenario : Scenario
    cases : list of Case
        The cases run, in order; ``results`` holds each one's array by case name.
    results : dict of str to numpy.ndarray
        Case name -> the structured array of its run (``time`` [s] and ``component.variable`` fields).
    out : Path
        Results root; every path written is checked to stay inside it.
    whole_horizon : bool
        Whether the runs covered the scenario's whole horizon (else only the CSVs are written).
    figures : bool
        Draw the figures.

    Returns
    -------
    (Path, list of Path)
        The scenario's folder and the files written.
    """
    from tcpa_fmi.orchestration.names import inside

    target = inside(Path(out), Path(out) / scenario.id)
    files = []
    for case in cases:
        path = inside(target, target / f"{case.name}.csv")
        write_case_csv(path, results[case.name])
        files.append(path)
    if whole_horizon:
        write_json(target / "metrics.json", [metrics_entry(case, case_metrics(scenario, results[case.name]))
                                             for case in cases])
        files.append(target / "metrics.json")
        if figures:
            from tcpa_fmi.orchestration.plots import plot_scenario

            files += plot_scenario(scenario, results, cases, target)
    return target, files
