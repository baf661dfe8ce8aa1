"""The sweep folder while a sweep runs: its configuration and one Parquet file per completed batch.

``DIR/<scenario>-sweep/sweep.json`` records what the sweep is (scenario,
``--vary``, samples, seed, cases, batch size, FMU hashes);
``parts/batch-NNNNN.parquet`` holds the rows of one completed batch, written
atomically (a temporary file renamed) as the batch arrives.  An interrupted
sweep therefore keeps every batch it completed, and ``--resume`` runs only the
missing ones, after checking that it is the same sweep.  A Parquet file is
readable only once its footer is written, so a part is either whole or absent;
at the end :meth:`SweepStore.compact` copies the parts, in batch order, into
``samples.parquet``.

A row is one run (sample, case); the columns, in ``samples.csv``'s order
(:class:`Layout`):

- ``sample`` (int64), ``seed`` (uint64), ``case`` (string);
- one column per axis of the scenario: the case's label (its type, or the
  label's text when the cases' labels of an axis differ in type; null for a
  case without that axis);
- one float64 column per ``--vary`` target: the sampled value;
- one float64 column per metric: null for a run that failed, NaN for a
  metric the run could not compute;
- ``error`` (string): the failure's message as the FMU gave it, empty for a
  run that succeeded (``samples.csv`` writes it on one line).
"""

from __future__ import annotations

import json
import logging
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from tcpa_fmi.orchestration.results import atomic_path, write_json
from tcpa_fmi.orchestration.scenario import Case, Scenario
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError, Vary

logger = logging.getLogger(__name__)

CONFIG = "sweep.json"
PARTS = "parts"
SAMPLES = "samples.parquet"
ROW_GROUP = 8192
"""Rows per row group of ``samples.parquet`` (the parts' rows gathered up to this many).  The Parquet writer's
resident memory grows with the row group, and so does what a reader of one row group at a time holds (the
summary, the figures); measured on a sweep of two targets and six metrics, the client's peak at 10^5 runs:
324 MB at 16,384 rows, 304 MB at 8,192 (60 MB more at 65,536 than at 16,384).  It stays the same for any size
of sweep; readers take any row group size."""


def read_parquet(path: Path, columns: list[str] | None = None) -> pa.Table:
    """The table (or ``columns``) of one Parquet file.

    Read through :class:`pyarrow.parquet.ParquetFile`, not ``pyarrow.parquet.read_table``: the latter goes
    through pyarrow's dataset layer, whose libraries add about 60 MB to the client's resident memory on
    first use, for nothing a single file needs.  Read in the calling thread (``use_threads=False``): the
    decoding threads' own heaps of pyarrow's allocator keep what they freed, which made the client's peak
    memory grow with the sweep's size (by about 15 MB at 10^5 runs).
    """
    with pq.ParquetFile(path) as file:
        return file.read(columns=columns, use_threads=False)


class SampleColumns:
    """The columns of ``samples.parquet`` as NumPy arrays, read one at a time when asked for.

    Each row's case (its number in ``cases``) and whether its run succeeded are read first, a row group at a
    time, and kept as two small arrays; a metric or sampled value is then read as one float64 column (null
    as NaN).  Holding one column of float64 at a time, not the table's strings, keeps the client's memory
    near 9 bytes a run for the summary and the figures.

    Parameters
    ----------
    path : Path
        ``samples.parquet``.
    cases : sequence of str
        The sweep's case names.
    """

    def __init__(self, path: Path, cases: list[str] | tuple[str, ...]):
        self.path = Path(path)
        self.cases = tuple(cases)
        known = pa.array(self.cases, pa.string())
        codes, ok = [], []
        with pq.ParquetFile(self.path) as file:
            for group in range(file.num_row_groups):
                table = file.read_row_group(group, columns=["case", "error"], use_threads=False)
                codes.append(pc.index_in(table.column("case"), value_set=known).to_numpy(zero_copy_only=False))
                ok.append(pc.equal(table.column("error"), "").to_numpy(zero_copy_only=False))
        self.case = np.concatenate(codes).astype(np.int64) if codes else np.empty(0, np.int64)
        """Each row's case number in :attr:`cases`."""
        self.ok = np.concatenate(ok).astype(bool) if ok else np.empty(0, bool)
        """Whether each row's run succeeded (its ``error`` is empty)."""

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` (a float column: a metric or a sampled value) as float64, null as NaN."""
        with pq.ParquetFile(self.path) as file:
            return file.read(columns=[name], use_threads=False).column(0).to_numpy(zero_copy_only=False).astype(np.float64)

    def succeeded(self, case: str) -> np.ndarray:
        """The mask of the successful runs of ``case``."""
        return self.ok & (self.case == self.cases.index(case))


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    return str(value)


@dataclass(frozen=True)
class Layout:
    """The columns of a sweep's Parquet files, for its scenario, cases and ``--vary`` targets."""

    axes: tuple[str, ...]
    targets: tuple[str, ...]
    metrics: tuple[str, ...]
    cases: tuple[Case, ...]
    labels: dict[str, pa.Array]
    """Axis -> the label of each case, in case order (typed, or as text when the types differ)."""

    @classmethod
    def of(cls, scenario: Scenario, cases: list[Case] | tuple[Case, ...], varies: tuple[Vary, ...]) -> "Layout":
        labels = {}
        for axis in scenario.axes:
            raw = [c.labels.get(axis) for c in cases]
            try:
                labels[axis] = pa.array(raw)
            except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: the labels as samples.csv writes them
                labels[axis] = pa.array([None if v is None else _cell(v) for v in raw], pa.string())
            if labels[axis].type == pa.null():
                labels[axis] = labels[axis].cast(pa.string())
        return cls(tuple(scenario.axes), tuple(v.target for v in varies), tuple(m.name for m in scenario.metrics),
                   tuple(cases), labels)

    @property
    def schema(self) -> pa.Schema:
        return pa.schema([("sample", pa.int64()), ("seed", pa.uint64()), ("case", pa.string()),
                          *((a, self.labels[a].type) for a in self.axes), *((t, pa.float64()) for t in self.targets),
                          *((m, pa.float64()) for m in self.metrics), ("error", pa.string())])

    def table(self, batch, metrics: np.ndarray, errors: dict[int, str]) -> pa.Table:
        """The rows of a :class:`~tcpa_fmi.orchestration.sweeps.execution.Batch`, each sample running every
        case, with the batch's metrics (one row per run) and errors (run number -> message)."""
        n_cases = len(self.cases)
        n = len(batch) * n_cases
        failed = np.zeros(n, dtype=bool)
        failed[list(errors)] = True
        message = [""] * n
        for i, text in errors.items():
            message[i] = text
        columns = [pa.array(np.repeat(batch.samples.astype(np.int64), n_cases)),
                   pa.array(np.repeat(batch.seeds.astype(np.uint64), n_cases)),
                   pa.array([c.name for c in self.cases] * len(batch), pa.string())]
        take = pa.array(np.tile(np.arange(n_cases), len(batch)))
        columns += [self.labels[a].take(take) for a in self.axes]
        order = [batch.targets.index(t) for t in self.targets]  # the batch's values as (run, target)
        values = batch.values.reshape(n, len(batch.targets))
        columns += [pa.array(np.ascontiguousarray(values[:, j])) for j in order]
        columns += [pa.array(np.ascontiguousarray(metrics[:, j]), mask=failed) for j in range(len(self.metrics))]
        columns.append(pa.array(message, pa.string()))
        return pa.Table.from_arrays(columns, schema=self.schema)


def table_rows(table: pa.Table, layout: Layout) -> Iterator[dict[str, Any]]:
    """The rows of a table of :class:`Layout` as dicts: sample, seed, case, its labels (those of the case),
    values, metrics (none for a failed run), error."""
    data = {name: table.column(name).to_pylist() for name in table.column_names}
    labels = {c.name: c.labels for c in layout.cases}
    for i in range(table.num_rows):
        error = data["error"][i]
        yield {"sample": data["sample"][i], "seed": data["seed"][i], "case": data["case"][i],
               "labels": dict(labels[data["case"][i]]),
               "values": {t: math.nan if data[t][i] is None else data[t][i] for t in layout.targets},
               "metrics": {} if error else {m: math.nan if data[m][i] is None else data[m][i]
                                            for m in layout.metrics},
               "error": error}


class SweepStore:
    """Configuration and completed batches of the sweep in ``folder``."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.parts = self.folder / PARTS

    def start(self, config: dict[str, Any], resume: bool) -> set[int]:
        """Begin or resume the sweep described by ``config``; return the indices of the completed batches.

        Without ``resume`` any previous batches in the folder are removed.  With
        ``resume`` the folder's ``sweep.json`` must describe the same sweep.

        Raises
        ------
        SweepOptionError
            ``--resume`` of a folder holding a different sweep (names the fields that differ).
        """
        config = json.loads(json.dumps(config))
        path = self.folder / CONFIG
        if resume and path.is_file():
            previous = json.loads(path.read_text(encoding="utf-8"))
            differ = [f"{key} was {previous.get(key)!r}, now {config[key]!r}" for key in config
                      if previous.get(key) != config[key]]
            if differ:
                raise SweepOptionError("--resume", str(self.folder),
                                       f"holds a different sweep: {'; '.join(differ)} (run without --resume "
                                       "to start over)")
            return self.completed()
        if resume:
            logger.info("%s: no sweep to resume, starting one", self.folder)
        shutil.rmtree(self.parts, ignore_errors=True)
        write_json(path, config)
        return set()

    def previous_batch_size(self) -> int | None:
        """The batch size recorded in the folder's ``sweep.json``, if it holds one (what ``--resume`` keeps)."""
        try:
            size = json.loads((self.folder / CONFIG).read_text(encoding="utf-8")).get("batch_size")
        except (OSError, json.JSONDecodeError, AttributeError):
            return None
        return size if isinstance(size, int) and not isinstance(size, bool) and size >= 1 else None

    def part(self, index: int) -> Path:
        return self.parts / f"batch-{index:05d}.parquet"

    def completed(self) -> set[int]:
        """Indices of the batches whose part is on disk and readable (its footer written)."""
        done = set()
        for path in sorted(self.parts.glob("batch-*.parquet")):
            try:
                pq.read_metadata(path)
                done.add(int(path.stem.split("-")[1]))
            except (OSError, ValueError, pa.ArrowException) as exc:  # not written by this module: run it again
                logger.warning("%s: unreadable (%s), its batch runs again", path, exc)
        return done

    def write_batch(self, index: int, table: pa.Table) -> None:
        """Write one completed batch atomically."""
        self.parts.mkdir(parents=True, exist_ok=True)
        with atomic_path(self.part(index)) as tmp:
            pq.write_table(table, tmp)

    def read_batch(self, index: int) -> pa.Table:
        """The rows of completed batch ``index``."""
        return read_parquet(self.part(index))

    def compact(self, batches: int, schema: pa.Schema) -> Path:
        """Copy parts ``0 .. batches - 1``, in order, into ``samples.parquet`` (written atomically); its path.

        Raises
        ------
        FileNotFoundError
            If a part is missing.
        """
        path = self.folder / SAMPLES
        with atomic_path(path) as tmp:
            with pq.ParquetWriter(tmp, schema) as writer:
                pending: list[pa.Table] = []
                rows = 0
                for index in range(batches):
                    table = self.read_batch(index)
                    pending.append(table)
                    rows += table.num_rows
                    if rows >= ROW_GROUP:
                        writer.write_table(pa.concat_tables(pending), row_group_size=ROW_GROUP)
                        pending, rows = [], 0
                if pending:
                    writer.write_table(pa.concat_tables(pending), row_group_size=ROW_GROUP)
        return path
