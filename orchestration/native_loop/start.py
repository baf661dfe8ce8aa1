"""A run's start in C: ``cosim_start`` of ``orchestration/core/cosim_start.c`` over a plan's FMI 2.0 instances.

:class:`NativeStart` lays out, once per set of instances and start-value arrays, the ``CosimStart`` table of
each instance's ``fmi2Reset``, ``fmi2SetupExperiment``, setter calls (the arrays of its
:class:`~tcpa_fmi.orchestration.start_calls.StartCalls`, which a sweep's run refills in place),
``fmi2EnterInitializationMode`` and ``fmi2ExitInitializationMode``, taken from FMPy's loaded libraries; a run
then makes all of them in one call.  These are the calls :meth:`Master._initialise
<tcpa_fmi.orchestration.master.Master._initialise>` makes one by one, in its order.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Sequence

from tcpa_fmi.orchestration.native_loop import _address, _Failure
from tcpa_fmi.orchestration.start_calls import StartCalls

CALLS = ("fmi2Reset", "fmi2SetupExperiment", "set start values", "fmi2EnterInitializationMode",
         "fmi2ExitInitializationMode")
"""The calls by the code ``cosim_start.c`` reports in a failure (COSIM_RESET, ...)."""

_TYPES = {"fmi2SetReal": 0, "fmi2SetInteger": 1, "fmi2SetBoolean": 1, "fmi2SetString": 2}
"""FMPy's setter -> COSIM_START_* of its values (fmi2Boolean is an int)."""


class _StartCall(ctypes.Structure):
    """``CosimStartCall`` of cosim_start.h."""

    _fields_ = [("type", ctypes.c_int), ("function", ctypes.c_void_p), ("vr", ctypes.c_void_p),
                ("n", ctypes.c_size_t), ("values", ctypes.c_void_p)]


class _Start(ctypes.Structure):
    """``CosimStart`` of cosim_start.h."""

    _fields_ = [("instance", ctypes.c_void_p), ("reset", ctypes.c_int), ("reset_call", ctypes.c_void_p),
                ("setup_experiment", ctypes.c_void_p), ("enter_initialization", ctypes.c_void_p),
                ("exit_initialization", ctypes.c_void_p), ("starts", ctypes.c_void_p), ("n_starts", ctypes.c_size_t)]


@dataclass(frozen=True)
class StartFailure:
    """A call of a run's start that returned a status above fmi2Warning."""

    instance: int
    """Index of the instance in the table."""
    call: str
    """One of :data:`CALLS`."""
    function: str
    """The FMI function that failed (the setter, for ``"set start values"``)."""
    status: int
    """The fmi2Status returned."""


class NativeStart:
    """The start of a run of FMI 2.0 co-simulation instances, in one C call.

    Parameters
    ----------
    library : ctypes.CDLL
        The loop library (:func:`~tcpa_fmi.orchestration.native_loop.load_library`).
    starts : sequence of StartCalls
        Each instance's start values (its FMU, an ``FMU2Slave``, is the instance); the table points into
        their arrays, so values refilled there (:meth:`StartCalls.update`) are what the next call sets.
    """

    def __init__(self, library: ctypes.CDLL, starts: Sequence[StartCalls]):
        self._run = library.cosim_start
        self._run.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double, ctypes.c_double,
                              ctypes.POINTER(_Failure)]
        self._run.restype = ctypes.c_int
        self.starts = tuple(starts)
        self._table = (_Start * len(self.starts))()
        self._calls = []
        for entry, kept in zip(self._table, self.starts):
            dll = kept.fmu.dll
            calls = (_StartCall * len(kept.calls))(*(
                _StartCall(_TYPES[function], _address(getattr(dll, function)), ctypes.addressof(vrs), n,
                           ctypes.addressof(values)) for function, vrs, n, values in kept.calls))
            self._calls.append(calls)
            entry.instance = kept.fmu.component
            entry.reset_call, entry.setup_experiment = _address(dll.fmi2Reset), _address(dll.fmi2SetupExperiment)
            entry.enter_initialization = _address(dll.fmi2EnterInitializationMode)
            entry.exit_initialization = _address(dll.fmi2ExitInitializationMode)
            entry.starts, entry.n_starts = ctypes.addressof(calls), len(kept.calls)
        self._failure = _Failure()

    def fits(self, starts: Sequence[StartCalls]) -> bool:
        """Whether the table is that of ``starts`` (the same objects, in order)."""
        return len(starts) == len(self.starts) and all(a is b for a, b in zip(starts, self.starts))

    def __call__(self, reset: Sequence[bool], t0: float, stop_time: float, first: int = 0) -> StartFailure | None:
        """Reset (where ``reset[i]``) and initialise instances ``first ..`` for a run from ``t0`` to
        ``stop_time`` [s]; the failure, if a call failed (the instances before it are initialised)."""
        table = self._table
        for i in range(first, len(table)):
            table[i].reset = reset[i]
        status = self._run(ctypes.addressof(table) + first * ctypes.sizeof(_Start), len(table) - first, t0,
                           stop_time, ctypes.byref(self._failure))
        if status <= 1:
            return None
        failure = self._failure
        i = first + failure.component
        call = CALLS[failure.call]
        function = self.starts[i].calls[failure.k][0] if call == "set start values" else call
        return StartFailure(i, call, function, failure.status)
