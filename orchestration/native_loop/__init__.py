"""The master's hot loop in C: one call per event-free segment, through ctypes.

:class:`SegmentRunner` hands ``loop.c`` the FMUs' ``fmi2GetReal``,
``fmi2SetReal`` and ``fmi2DoStep`` function pointers (taken from FMPy's
loaded libraries), their component handles, the value-reference and value
buffers and the copy plan of :class:`orchestration.master._LoopPlan`, and a
preallocated float64 array for the recorded rows.  The C loop runs exactly
the Python loop's calls in the same order and only copies doubles, so its
rows are bit-identical; it works with native and pythonfmu FMUs alike (the
call goes out through ``ctypes.CDLL``, which releases the GIL; a pythonfmu
FMU takes it back for its own Python code, as when FMPy calls it).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from orchestration.native_loop.build import NativeLoopBuildError, build_library

__all__ = ["CALLS", "LoopFailure", "NativeLoopBuildError", "SegmentRunner", "build_library", "load_library"]

CALLS = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")
"""Names of the calls by the code ``loop.c`` reports in a failure."""

CHUNK = 1 << 20
"""Communication points per C call at most, so Ctrl-C is seen within about a second."""

_DOUBLE = ctypes.sizeof(ctypes.c_double)


class _Component(ctypes.Structure):
    _fields_ = [
        ("get_real", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
        ("component", ctypes.c_void_p),
        ("n_state", ctypes.c_size_t), ("state_vr", ctypes.c_void_p), ("state_val", ctypes.c_void_p),
        ("n_ft", ctypes.c_size_t), ("ft_vr", ctypes.c_void_p), ("ft_val", ctypes.c_void_p),
        ("n_in", ctypes.c_size_t), ("in_vr", ctypes.c_void_p), ("in_val", ctypes.c_void_p),
        ("in_src", ctypes.c_void_p),
    ]


class _Failure(ctypes.Structure):
    _fields_ = [("component", ctypes.c_int), ("call", ctypes.c_int), ("k", ctypes.c_longlong),
                ("status", ctypes.c_int)]


@dataclass(frozen=True)
class LoopFailure:
    """A call of the C loop that returned a status above fmi2Warning."""

    component: int
    """Index of the component in the runner's ``components``."""
    call: str
    """``fmi2GetReal``, ``fmi2SetReal`` or ``fmi2DoStep``."""
    k: int
    """Communication point (t = k h)."""
    status: int
    """The fmi2Status returned."""


def load_library(path: Path | None = None) -> ctypes.CDLL:
    """Load the loop library (building it first if needed) and declare ``tcpa_loop_run``.

    Raises
    ------
    NativeLoopBuildError
        If the library cannot be built.
    """
    library = ctypes.CDLL(str(path or build_library()))
    run = library.tcpa_loop_run
    run.argtypes = [ctypes.POINTER(_Component), ctypes.c_int, ctypes.c_longlong, ctypes.c_longlong,
                    ctypes.c_longlong, ctypes.c_double, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p,
                    ctypes.POINTER(_Failure)]
    run.restype = ctypes.c_int
    return library


def _address(function) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value


def _element(buffer, index: int) -> int:
    return ctypes.addressof(buffer) + index * _DOUBLE


class SegmentRunner:
    """The C side of one case's loop plan.

    Parameters
    ----------
    library : ctypes.CDLL
        From :func:`load_library`.
    components : sequence of dict
        The plan's entries in signal-flow order, each with ``dll`` (FMPy's
        loaded library), ``c`` (component handle), ``state``, ``ft`` and
        ``inputs`` as ``(n, value references, values)`` ctypes buffers and
        ``copies``: ``(input index, source values buffer, index)`` per input.
    record : sequence of tuple
        ``(values buffer, index)`` per recorded column, in column order.

    The runner keeps references to every buffer it points into.
    """

    def __init__(self, library: ctypes.CDLL, components: Sequence[dict[str, Any]],
                 record: Sequence[tuple[Any, int]]):
        self._run = library.tcpa_loop_run
        self._keep = [components, record]
        self._components = (_Component * len(components))()
        for entry, e in zip(self._components, components):
            dll = e["dll"]
            n_in, in_vr, in_val = e["inputs"]
            sources = (ctypes.c_void_p * n_in)()
            for i, buffer, j in e["copies"]:
                sources[i] = _element(buffer, j)
            self._keep.append(sources)
            entry.get_real, entry.set_real = _address(dll.fmi2GetReal), _address(dll.fmi2SetReal)
            entry.do_step = _address(dll.fmi2DoStep)
            entry.component = e["c"]
            entry.n_state, entry.state_vr, entry.state_val = _sized(e["state"])
            entry.n_ft, entry.ft_vr, entry.ft_val = _sized(e["ft"])
            entry.n_in, entry.in_vr, entry.in_val = _sized(e["inputs"])
            entry.in_src = ctypes.addressof(sources)
        self._record = (ctypes.c_void_p * len(record))(*[_element(buffer, j) for buffer, j in record])
        self.width = len(record)

    def run(self, k_begin: int, k_end: int, n_steps: int, h: float, rows: np.ndarray) -> LoopFailure | None:
        """Run communication points ``k_begin .. k_end - 1`` into ``rows``; the failure, if a call failed.

        Parameters
        ----------
        k_begin, k_end : int
            The segment (no event inside it); ``k_end <= n_steps + 1``.
        n_steps : int
            Last communication point of the run (no step after it).
        h : float
            Communication step size [s].
        rows : numpy.ndarray
            C-contiguous float64 array of shape ``(n_steps + 1, width)``.
        """
        if rows.dtype != np.float64 or not rows.flags.c_contiguous or rows.shape != (n_steps + 1, self.width):
            raise ValueError(f"rows must be a C-contiguous float64 array of shape {(n_steps + 1, self.width)}")
        if not 0 <= k_begin <= k_end <= n_steps + 1:
            raise ValueError(f"segment {k_begin}..{k_end} outside 0..{n_steps + 1}")
        failure = _Failure()
        for start in range(k_begin, k_end, CHUNK):
            stop = min(start + CHUNK, k_end)
            if self._run(self._components, len(self._components), start, stop, n_steps, h, self._record,
                         self.width, rows.ctypes.data, ctypes.byref(failure)):
                return LoopFailure(failure.component, CALLS[failure.call], failure.k, failure.status)
        return None


def _sized(buffers) -> tuple[int, int, int]:
    n, vrs, vals = buffers
    return n, ctypes.addressof(vrs), ctypes.addressof(vals)
