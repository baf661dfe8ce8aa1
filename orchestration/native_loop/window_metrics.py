"""A sweep's metrics of a run in C: ``cosim_window_metrics`` of ``orchestration/core/window_metrics.c``.

:class:`NativeWindowMetrics` computes the metrics of one evaluation window straight from the loop's rows
(the output and reference columns, strided), each equal to its :mod:`tcpa_fmi.metrics` function's value bit
for bit; the metrics the C file does not have (``rmse``: NumPy's pairwise sum is its definition) go
through :func:`tcpa_fmi.metrics.window_metrics` on views of the same rows.
"""

from __future__ import annotations

import ctypes
from typing import Callable, Sequence

import numpy as np

from tcpa_fmi.metrics import Scratch, window_metrics
from tcpa_fmi.orchestration.native_loop import _DOUBLE

KINDS = {"overshoot_pct": 0, "rise_time_s": 1, "settling_time_s": 2, "max_error": 3, "minimum": 4, "maximum": 5,
         "steady_state_error": 6}
"""Metric name -> its ``METRIC_*`` code in window_metrics.h: the metrics computed in C."""


class NativeWindowMetrics:
    """The metrics ``kinds`` (names of :data:`tcpa_fmi.metrics.METRICS`) of a window of a run's rows.

    Parameters
    ----------
    library : ctypes.CDLL
        The loop library (:func:`~tcpa_fmi.orchestration.native_loop.load_library`).
    kinds : sequence of str
    """

    def __init__(self, library: ctypes.CDLL, kinds: Sequence[str]):
        self._function = library.cosim_window_metrics
        self._function.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                   ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        self._function.restype = None
        self.kinds = list(kinds)
        native = [i for i, kind in enumerate(self.kinds) if kind in KINDS]
        self._native = np.array(native, dtype=np.intp)
        self._codes = (ctypes.c_int * len(native))(*(KINDS[self.kinds[i]] for i in native))
        self._python = np.array([i for i in range(len(self.kinds)) if i not in native], dtype=np.intp)
        self._python_kinds = [self.kinds[i] for i in self._python]

    def bind(self, time: np.ndarray, rows: np.ndarray, window: slice, output: int, reference: int,
             scratch: Scratch | None = None) -> Callable[[], np.ndarray]:
        """A call computing the metrics of ``time[window]`` [s] and the columns ``output`` (y) and ``reference``
        (r) of ``rows[window]`` (C-contiguous float64, one row per sample of ``time``) as they are when it is
        made, in :attr:`kinds` order: for the runs that write one rows buffer again and again.

        Raises
        ------
        ValueError
            Arrays the C code cannot read, or an empty window.
        """
        start, stop, step = window.indices(len(time))
        if not (rows.dtype == np.float64 and rows.flags.c_contiguous and time.dtype == np.float64
                and time.flags.c_contiguous and rows.ndim == 2 and step == 1
                and 0 <= start < stop <= min(len(time), len(rows))):
            raise ValueError("time and rows must be C-contiguous float64 arrays holding a non-empty window")
        values = np.empty(len(self.kinds))
        native = np.empty(len(self._native))
        width = rows.shape[1]
        first = rows.ctypes.data + start * width * _DOUBLE
        arguments = (ctypes.c_void_p(time.ctypes.data + start * _DOUBLE), ctypes.c_void_p(first + output * _DOUBLE),
                     ctypes.c_void_p(first + reference * _DOUBLE), stop - start, width, self._codes,
                     len(self._codes), ctypes.c_void_p(native.ctypes.data))
        function, at, python, kinds = self._function, self._native, self._python, self._python_kinds
        t, y, r = time[window], rows[window, output], rows[window, reference]

        def compute() -> np.ndarray:
            if len(at):
                function(*arguments)
                values[at] = native
            if len(python):
                values[python] = window_metrics(kinds, t, y, r, scratch)
            return values

        return compute  # t, y and r are views: they keep time and rows alive with it

    def __call__(self, time: np.ndarray, rows: np.ndarray, window: slice, output: int, reference: int,
                 scratch: Scratch | None = None) -> np.ndarray:
        """The metrics of one window now (:meth:`bind` and call), a new array."""
        return self.bind(time, rows, window, output, reference, scratch)().copy()
