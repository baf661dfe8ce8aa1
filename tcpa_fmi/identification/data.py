"""Pulse-response records for identification: reading and validation (SPEC 3, ``ch2_ident``).

A record is a CSV file with a header row and one row per sample:

    time,v,y
    0.000,0.0,0.0
    0.001,0.0,0.0
    ...

``time`` [s] uniformly spaced and strictly increasing, ``v`` the applied voltage
[V], ``y`` the measured contraction [%].  FMPy result files (``fmpy.util.write_csv``
quotes the header names, e.g. ``"time","plant.v","plant.y"``) are read with an
explicit column mapping, ``columns={"v": "plant.v", "y": "plant.y"}``.

The header is parsed with the :mod:`csv` module (it handles quoted names) and
the numbers by :func:`numpy.loadtxt`; a file it cannot read as plain numbers,
or whose record fails a check, is read again row by row with the :mod:`csv`
module, and every problem raises :class:`IdentificationDataError` naming the
file and the line or column at fault.  Line numbers are those of the file,
header = line 1.
"""

from __future__ import annotations

import csv
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np
from tcpa_fmi.errors import TcpaFmiError

#: Columns a record must provide, by role: role -> default column name.
DEFAULT_COLUMNS: Mapping[str, str] = {"time": "time", "v": "v", "y": "y"}

#: Relative tolerance on the sample spacing: |dt_k - dt| <= TIME_TOLERANCE * dt.
#: 1 % allows times written with a few significant digits fewer than a double.
TIME_TOLERANCE = 0.01


class IdentificationDataError(TcpaFmiError, ValueError):
    """An identification record is unreadable or unfit; the message names the file and row or column."""


@dataclass(frozen=True)
class PulseResponse:
    """A validated, uniformly sampled input/output record.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times [s], strictly increasing, uniform spacing ``dt``.
    v : numpy.ndarray
        Applied voltage [V], held over each sample interval.
    y : numpy.ndarray
        Measured contraction [%].
    source : str
        Where the record came from (file path, or a label for in-memory data).
    """

    time: np.ndarray
    v: np.ndarray
    y: np.ndarray
    source: str = "<array>"

    @property
    def dt(self) -> float:
        """Sample time [s] (mean spacing)."""
        return float((self.time[-1] - self.time[0]) / (len(self.time) - 1))

    @property
    def u(self) -> np.ndarray:
        """Squared-voltage input u = v^2 [V^2]."""
        return self.v * self.v

    def __len__(self) -> int:
        return len(self.time)


def from_arrays(time, v, y, source: str = "<array>") -> PulseResponse:
    """Validate in-memory arrays as a :class:`PulseResponse`.

    Parameters
    ----------
    time : array_like
        Sample times [s].
    v : array_like
        Voltage [V].
    y : array_like
        Contraction [%].
    source : str
        Label used in error messages.

    Raises
    ------
    IdentificationDataError
        On NaN/inf, unequal lengths, non-monotonic or non-uniform time, or a
        constant input.  Rows are reported 0-based as array indices.
    """
    arrays = {}
    for name, values in (("time", time), ("v", v), ("y", y)):
        a = np.asarray(values, dtype=float)
        if a.ndim != 1:
            raise IdentificationDataError(f"{source}: column '{name}' must be one-dimensional")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise IdentificationDataError(
                f"{source}: index {bad[0]}, column '{name}': value {float(a[bad[0]])} is not a finite number"
            )
        arrays[name] = a
    lengths = {name: len(a) for name, a in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise IdentificationDataError(f"{source}: columns have different lengths {lengths}")
    _check(arrays, source, lines=range(len(arrays["time"])), row_word="index")
    return PulseResponse(arrays["time"], arrays["v"], arrays["y"], source)


def read_pulse_response(path: str | Path, columns: Mapping[str, str] | None = None) -> PulseResponse:
    """Read and validate a pulse-response CSV file.

    Parameters
    ----------
    path : str or Path
        CSV file with a header row.
    columns : mapping, optional
        Column name for each role ``"time"``, ``"v"``, ``"y"``; roles left out
        keep their default name (:data:`DEFAULT_COLUMNS`).  Example for an FMPy
        result: ``{"v": "plant.v", "y": "plant.y"}``.

    Returns
    -------
    PulseResponse

    Raises
    ------
    IdentificationDataError
        If the file cannot be read, a column is missing, a field is empty or not
        a number (line and column named), time is not strictly increasing or
        not uniform (line named), or v is constant.
    """
    label = str(path)
    mapping = dict(DEFAULT_COLUMNS)
    if columns:
        unknown = sorted(set(columns) - set(DEFAULT_COLUMNS))
        if unknown:
            raise IdentificationDataError(
                f"{label}: unknown column role(s) {unknown}; roles are {sorted(DEFAULT_COLUMNS)}"
            )
        mapping.update(columns)
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            header = next(csv.reader(handle), None)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise IdentificationDataError(f"{label}: cannot read: {exc}") from exc
    if header is None:
        raise IdentificationDataError(f"{label}: empty file (expected a header row {', '.join(mapping.values())})")
    header = [name.strip() for name in header]
    missing = [f"'{name}' (for {role})" for role, name in mapping.items() if name not in header]
    if missing:
        raise IdentificationDataError(
            f"{label}: line 1 (header): missing column {', '.join(missing)}; found {header}"
        )
    index = {role: header.index(name) for role, name in mapping.items()}
    numbers = _plain_numbers(path, len(header))
    if numbers is not None:
        named = {role: numbers[:, index[role]].copy() for role in ("time", "v", "y")}
        try:
            _check(named, label, lines=range(2, len(numbers) + 2), row_word="line", names=mapping)
        except IdentificationDataError:
            pass  # its line may be off by blank lines: the row-by-row reader names it
        else:
            return PulseResponse(named["time"], named["v"], named["y"], label)
    return _read_row_by_row(path, label, header, index, mapping)


def _plain_numbers(path: str | Path, width: int) -> np.ndarray | None:
    """The rows after the header as a (rows, ``width``) float array, or None unless every field is a finite number.

    :func:`numpy.loadtxt` parses a number as Python's ``float`` does (correctly rounded), in C.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data": the rows are checked here
            numbers = np.loadtxt(path, delimiter=",", skiprows=1, comments=None, ndmin=2, dtype=float,
                                 encoding="utf-8")
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if numbers.shape[0] == 0 or numbers.shape[1] != width or not np.isfinite(numbers).all():
        return None
    return numbers


def _read_row_by_row(path: str | Path, label: str, header: list[str], index: Mapping[str, int],
                     mapping: Mapping[str, str]) -> PulseResponse:
    """:func:`read_pulse_response` with the :mod:`csv` module, field by field: raises naming what is wrong."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise IdentificationDataError(f"{label}: cannot read: {exc}") from exc
    body = [(line, row) for line, row in enumerate(rows[1:], start=2) if row]  # blank lines skipped
    values = {role: np.empty(len(body)) for role in mapping}
    for k, (line, row) in enumerate(body):
        if len(row) != len(header):
            raise IdentificationDataError(
                f"{label}: line {line}: {len(row)} fields, the header has {len(header)}"
            )
        for role, col in index.items():
            text = row[col].strip()
            try:
                number = float(text)
            except ValueError:
                number = math.nan
            if not math.isfinite(number):
                shown = repr(text) if text else "empty"
                raise IdentificationDataError(
                    f"{label}: line {line}, column '{mapping[role]}': {shown} is not a finite number"
                )
            values[role][k] = number
    named = {"time": values["time"], "v": values["v"], "y": values["y"]}
    _check(named, label, lines=[line for line, _ in body], row_word="line", names=mapping)
    return PulseResponse(named["time"], named["v"], named["y"], label)


def minimum_samples(order: int, block_rows: int, decimation: int) -> int:
    """Fewest raw samples N4SID needs for ``order`` with ``block_rows`` at ``decimation``.

    The block Hankel matrices need 2 * block_rows rows of data and at least
    10 times as many columns as rows (4 * block_rows) so the projections average
    the noise; block_rows must exceed the order.
    """
    rows = max(block_rows, order + 1)
    return decimation * (2 * rows + 40 * rows)


def check_length(data: PulseResponse, order: int, block_rows: int, decimation: int) -> None:
    """Raise :class:`IdentificationDataError` if ``data`` is too short for the identification."""
    needed = minimum_samples(order, block_rows, decimation)
    if len(data) < needed:
        raise IdentificationDataError(
            f"{data.source}: {len(data)} samples are too few for order {order} "
            f"(block rows {block_rows}, decimation {decimation}): need at least {needed}"
        )


def _check(arrays, label: str, lines, row_word: str, names: Mapping[str, str] | None = None) -> None:
    names = names or DEFAULT_COLUMNS
    t = arrays["time"]
    if len(t) < 3:
        raise IdentificationDataError(f"{label}: only {len(t)} data rows, need at least 3")
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        k = bad[0] + 1
        raise IdentificationDataError(
            f"{label}: {row_word} {lines[k]}, column '{names['time']}': time {float(t[k])!r} does not "
            f"increase (previous {float(t[k - 1])!r})"
        )
    dt = (t[-1] - t[0]) / (len(t) - 1)
    bad = np.flatnonzero(np.abs(steps - dt) > TIME_TOLERANCE * dt)
    if bad.size:
        k = bad[0] + 1
        raise IdentificationDataError(
            f"{label}: {row_word} {lines[k]}, column '{names['time']}': time step "
            f"{float(steps[k - 1]):.6g} s differs from the mean step {float(dt):.6g} s by more than "
            f"{TIME_TOLERANCE:.0%}: time must be uniform"
        )
    if np.ptp(arrays["v"] ** 2) == 0.0:
        raise IdentificationDataError(
            f"{label}: column '{names['v']}' is constant ({float(arrays['v'][0])!r} V): u = v^2 does not "
            "excite the plant, nothing can be identified"
        )
