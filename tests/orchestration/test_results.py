"""The result CSV writer: the C writer's bytes equal numpy.savetxt's ``%.17g`` and Python's ``'%.17g' % x``."""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

from tcpa_fmi.orchestration import results
from tcpa_fmi.orchestration.results import write_case_csv, write_case_csv_savetxt

REPO = Path(__file__).resolve().parents[2]
SPECIAL = [0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, -2.2250738585072014e-308, 1.7976931348623157e308,
           1e-7, 1e-6, 9.9999999999999995e-7, 1e-5, 1e-4, 0.1, 0.5, 2.5, 1.0, -1.0, 3.0, 1e15, 1e16, 1e17,
           9.999999999999999e16, 99999999999999999.0, 2.0 ** 53, 2.0 ** 53 + 2, 2.0 ** 74, 2.0 ** 74 + 2 ** 22, 2.0 ** 75,
           1e22, 1e23, 0.30000000000000004, 123456789012345678.0, 1e-320, -1e300]


def format_rows(values: np.ndarray, width: int = 1) -> list[str]:
    """``csv_format_rows`` of the loop library on ``values`` (rows of ``width``), split into values."""
    writer = results._c_writer()
    assert writer is not None, "the loop library could not be built"
    table = np.ascontiguousarray(values, dtype=np.float64).reshape(-1, width)
    buffer = ctypes.create_string_buffer(table.size * results.CSV_VALUE_BYTES)
    written = writer(table.ctypes.data, table.shape[0], width, buffer, len(buffer))
    return [v for line in buffer.raw[:written].decode().splitlines() for v in line.split(",")]


def value_sets() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20261217)
    n = 200_000
    return {
        "special": np.array(SPECIAL),
        "random bit patterns": rng.integers(0, 2 ** 64, n, dtype=np.uint64).view(np.float64),
        "magnitudes 1e-12 to 1e25": rng.standard_normal(n) * 10.0 ** rng.integers(-12, 26, n),
        "1 ms time grid": np.arange(n) * 0.001,
        "integers": rng.integers(-10 ** 17, 10 ** 17, n).astype(np.float64),
        "powers of ten": np.array([10.0 ** p for p in range(-30, 31)] + [-(10.0 ** p) for p in range(-30, 31)]),
    }


@pytest.mark.parametrize("name", list(value_sets()))
def test_csv_format_rows_equals_python_percent_17g(name):
    values = value_sets()[name]
    got = format_rows(values)
    want = ["%.17g" % x for x in values.tolist()]
    mismatches = [(x, g, w) for x, g, w in zip(values.tolist(), got, want) if g != w]
    assert len(got) == len(want)
    assert mismatches == []


def structured(columns: dict[str, np.ndarray]) -> np.ndarray:
    n = len(next(iter(columns.values())))
    result = np.empty(n, dtype=[(name, np.float64) for name in columns])
    for name, column in columns.items():
        result[name] = column
    return result


def test_write_case_csv_bytes_equal_savetxt_with_special_values(tmp_path, monkeypatch):
    monkeypatch.setattr(results, "ROWS_PER_CHUNK", 7)  # several chunks and a partial last one
    special = np.array(SPECIAL)
    n = len(special)
    result = structured({"time": np.arange(n) * 0.001, "plant.y": special, "controller.u": special[::-1],
                         "controller.k": np.arange(n, dtype=np.float64) - 5})
    write_case_csv(tmp_path / "c.csv", result)
    write_case_csv_savetxt(tmp_path / "savetxt.csv", result)
    text = (tmp_path / "c.csv").read_bytes()
    assert text == (tmp_path / "savetxt.csv").read_bytes()
    assert text.startswith(b'"time","plant.y","controller.u","controller.k"\n')
    assert b",-0," in text and b",nan," in text and b",-inf," in text


def test_write_case_csv_of_no_rows_is_the_header(tmp_path):
    result = structured({"time": np.array([]), "plant.y": np.array([])})
    write_case_csv(tmp_path / "c.csv", result)
    write_case_csv_savetxt(tmp_path / "savetxt.csv", result)
    assert (tmp_path / "c.csv").read_bytes() == (tmp_path / "savetxt.csv").read_bytes() == b'"time","plant.y"\n'


REFERENCES = sorted((REPO / "orchestration" / "reference_results").rglob("*.csv"))[::6] + \
    sorted(REPO.glob("fmus/*/*_ref.csv"))[::4]


@pytest.mark.parametrize("reference", REFERENCES, ids=[str(p.relative_to(REPO)) for p in REFERENCES])
def test_write_case_csv_rewrites_a_committed_result_byte_for_byte(tmp_path, reference):
    write_case_csv(tmp_path / "again.csv", read_csv(reference))
    assert (tmp_path / "again.csv").read_bytes() == reference.read_bytes()
