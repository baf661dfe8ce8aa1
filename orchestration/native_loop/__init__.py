"""The master's loop: a plan bound to the instantiated FMUs, run a segment at a time in C or in Python.

:class:`BoundPlan` allocates, once per case, the buffers of a
:class:`~tcpa_fmi.orchestration.plan.LoopPlan` (value references, slots, input buffers)
next to the FMUs' ``fmi2GetReal``, ``fmi2SetReal`` and ``fmi2DoStep``
(taken from FMPy's loaded libraries; for an FMI 3.0 FMU ``fmi3GetFloat64``, ``fmi3SetFloat64`` and
``fmi3DoStep`` behind the FMI 2.0-shaped adapters of ``orchestration/core/fmi3_calls.c``, the same in
Python for the Python loop: a ``fmi3DoStep`` that returns early or asks to terminate is an error).  A segment (communication points
``k_begin .. k_end - 1``, no event inside) then runs either

- in C: :class:`NativeSegments` hands the plan to ``cosim_run`` of
  ``orchestration/core/cosim.c``, the co-simulation core the loop FMU compiles
  too, and a preallocated float64 array for the recorded rows; or
- in Python: :func:`python_segment`, the same calls in the same order, kept as
  the reference (the test oracle and ``--loop python``).

Both only copy doubles, so their rows are bit-identical.  The C loop works with
native and pythonfmu FMUs alike (the call goes out through ``ctypes.CDLL``,
which releases the GIL; a pythonfmu FMU takes it back for its own Python code,
as when FMPy calls it).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from tcpa_fmi.orchestration.native_loop.build import NativeLoopBuildError, build_library
from tcpa_fmi.orchestration.plan import LoopPlan

__all__ = ["CALLS", "BoundPlan", "LoopFailure", "NativeLoopBuildError", "NativeSegments", "build_library",
           "load_library", "python_segment"]

CALLS = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")
"""Names of the calls by the code ``cosim.c`` reports in a failure (COSIM_GET_REAL, ...)."""

CHUNK = 1 << 20
"""Communication points per C call at most, so Ctrl-C is seen within about a second."""

_DOUBLE = ctypes.sizeof(ctypes.c_double)


class _Component(ctypes.Structure):
    """``CosimComponent`` of cosim.h."""

    _fields_ = [
        ("get_real", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
        ("instance", ctypes.c_void_p),
        ("n_state", ctypes.c_size_t), ("state_vr", ctypes.c_void_p), ("state_slot", ctypes.c_size_t),
        ("n_feedthrough", ctypes.c_size_t), ("feedthrough_vr", ctypes.c_void_p),
        ("feedthrough_slot", ctypes.c_size_t),
        ("n_inputs", ctypes.c_size_t), ("input_vr", ctypes.c_void_p), ("input_slot", ctypes.c_void_p),
        ("input", ctypes.c_void_p),
    ]


class _Plan(ctypes.Structure):
    """``CosimPlan`` of cosim.h."""

    _fields_ = [("components", ctypes.c_void_p), ("n_components", ctypes.c_size_t), ("slots", ctypes.c_void_p),
                ("start_time", ctypes.c_double), ("step", ctypes.c_double)]


class _Fmi3Calls(ctypes.Structure):
    """``CosimFmi3`` of fmi3_calls.c: an FMI 3.0 instance and its calls, behind the core's FMI 2.0-shaped ones."""

    _fields_ = [("instance", ctypes.c_void_p), ("get_float64", ctypes.c_void_p), ("set_float64", ctypes.c_void_p),
                ("do_step", ctypes.c_void_p)]


class _Failure(ctypes.Structure):
    """``CosimFailure`` of cosim.h."""

    _fields_ = [("component", ctypes.c_size_t), ("call", ctypes.c_int), ("k", ctypes.c_longlong),
                ("status", ctypes.c_int)]


@dataclass(frozen=True)
class LoopFailure:
    """A call of the loop that returned a status above fmi2Warning."""

    component: int
    """Index of the component in the plan's ``components``."""
    call: str
    """``fmi2GetReal``, ``fmi2SetReal`` or ``fmi2DoStep``."""
    k: int
    """Communication point (t = t0 + k h)."""
    status: int
    """The fmi2Status returned."""


def load_library(path: Path | None = None) -> ctypes.CDLL:
    """Load the loop library (building it first if needed) and declare ``cosim_run``.

    Raises
    ------
    NativeLoopBuildError
        If the library cannot be built.
    """
    library = ctypes.CDLL(str(path or build_library()))
    run = library.cosim_run
    run.argtypes = [ctypes.POINTER(_Plan), ctypes.c_longlong, ctypes.c_longlong, ctypes.c_longlong, ctypes.c_void_p,
                    ctypes.c_size_t, ctypes.c_void_p, ctypes.POINTER(_Failure)]
    run.restype = ctypes.c_int
    return library


def _fmi3_calls(dll: Any):
    """The core's FMI 2.0-shaped calls on an FMI 3.0 instance, in Python (``fmi3_calls.c``, call for call)."""
    get_float64, set_float64, do_step3 = dll.fmi3GetFloat64, dll.fmi3SetFloat64, dll.fmi3DoStep
    event, terminate, early, last = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()
    refs = ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last)

    def get_real(instance, vr, n, values):
        return get_float64(instance, vr, n, values, n)

    def set_real(instance, vr, n, values):
        return set_float64(instance, vr, n, values, n)

    def do_step(instance, t, h, no_set_state_prior):
        event.value = terminate.value = early.value = False
        status = do_step3(instance, t, h, bool(no_set_state_prior), *refs)
        return 3 if status <= 1 and (early.value or terminate.value) else status

    return get_real, set_real, do_step


def _uints(values: Sequence[int]):
    return (ctypes.c_uint * len(values))(*values)


def _first_slot(ports, name: str) -> int:
    """The slot of the first port; the plan lays a component's ports of one kind out in consecutive slots."""
    slots = [p.slot for p in ports]
    if not slots:
        return 0
    if slots != list(range(slots[0], slots[0] + len(slots))):
        raise ValueError(f"{name}: the plan's output slots {slots} are not consecutive")
    return slots[0]


class _BoundComponent:
    """One component's functions, handle and buffers."""

    def __init__(self, entry, slave: Any, slots, fmi_version: int = 2):
        dll = slave.dll
        self.name = entry.name
        self.fmi_version = fmi_version
        if fmi_version == 3:
            self.fmi3 = (dll.fmi3GetFloat64, dll.fmi3SetFloat64, dll.fmi3DoStep)
            self.get_real, self.set_real, self.do_step = _fmi3_calls(dll)
        else:
            self.get_real, self.set_real, self.do_step = dll.fmi2GetReal, dll.fmi2SetReal, dll.fmi2DoStep
        self.instance = slave.component
        self.n_state, self.state_vr = len(entry.state), _uints([p.vr for p in entry.state])
        self.state_slot = _first_slot(entry.state, entry.name)
        self.n_feedthrough, self.feedthrough_vr = len(entry.feedthrough), _uints([p.vr for p in entry.feedthrough])
        self.feedthrough_slot = _first_slot(entry.feedthrough, entry.name)
        self.n_inputs, self.input_vr = len(entry.inputs), _uints([p.vr for p in entry.inputs])
        self.input_slot = (ctypes.c_size_t * self.n_inputs)(*[p.slot for p in entry.inputs])
        self.input = (ctypes.c_double * self.n_inputs)()
        # the slots the outputs are read into, as ctypes arrays sharing the slots' memory
        self.state = (ctypes.c_double * self.n_state).from_buffer(slots, self.state_slot * _DOUBLE)
        self.feedthrough = (ctypes.c_double * self.n_feedthrough).from_buffer(slots, self.feedthrough_slot * _DOUBLE)


class BoundPlan:
    """A plan bound to its instantiated FMI 2.0 or 3.0 FMUs, with every buffer of the loop, for one case.

    Parameters
    ----------
    plan : LoopPlan
    slaves : sequence
        FMPy ``FMU2Slave`` or ``FMU3Slave`` of each of the plan's components, in the plan's order.
    fmi_versions : sequence of int, optional
        The FMI version (2 or 3) of each; default: all 2.
    """

    def __init__(self, plan: LoopPlan, slaves: Sequence[Any], fmi_versions: Sequence[int] | None = None):
        self.plan = plan
        self.slots = (ctypes.c_double * max(plan.n_slots, 1))()
        versions = list(fmi_versions) if fmi_versions is not None else [2] * len(plan.components)
        self.components = [_BoundComponent(entry, slave, self.slots, version)
                           for entry, slave, version in zip(plan.components, slaves, versions)]
        self.record = (ctypes.c_size_t * len(plan.outputs))(*[o.slot for o in plan.outputs])

    @property
    def width(self) -> int:
        """Recorded values per row."""
        return len(self.record)


def python_segment(bound: BoundPlan, k_begin: int, k_end: int, n_steps: int, rows: np.ndarray) -> LoopFailure | None:
    """Communication points ``k_begin .. k_end - 1`` in Python: ``cosim_run`` of cosim.c, call for call."""
    flat: list[float] = []
    failure = _python_points(bound, k_begin, k_end, n_steps, flat.append)
    if failure is None and bound.width:
        rows[k_begin:k_begin + len(flat) // bound.width] = np.array(flat).reshape(-1, bound.width)
    return failure


def _python_points(bound: BoundPlan, k_begin: int, k_end: int, n_steps: int, append) -> LoopFailure | None:
    plan = bound.plan
    t0, h = plan.start_time, plan.step_size
    slots, record = bound.slots, list(bound.record)
    comps = list(enumerate(bound.components))
    state_reads = [(i, c.get_real, c.instance, c.n_state, c.state_vr, c.state) for i, c in comps if c.n_state]
    flow = [(i, c.set_real, c.get_real, c.instance, c.n_inputs, c.input_vr, list(enumerate(c.input_slot)), c.input,
             c.n_feedthrough, c.feedthrough_vr, c.feedthrough) for i, c in comps]
    steps = [(i, c.do_step, c.instance) for i, c in comps]
    for k in range(k_begin, k_end):
        for i, get_real, c, n, vrs, values in state_reads:
            status = get_real(c, vrs, n, values)
            if status > 1:
                return LoopFailure(i, "fmi2GetReal", k, status)
        for i, set_real, get_real, c, n_in, in_vrs, in_slots, in_values, n_ft, ft_vrs, ft_values in flow:
            if n_in:
                for j, slot in in_slots:
                    in_values[j] = slots[slot]
                status = set_real(c, in_vrs, n_in, in_values)
                if status > 1:
                    return LoopFailure(i, "fmi2SetReal", k, status)
            if n_ft:
                status = get_real(c, ft_vrs, n_ft, ft_values)
                if status > 1:
                    return LoopFailure(i, "fmi2GetReal", k, status)
        for j in record:
            append(slots[j])
        if k == n_steps:
            break
        t = t0 + k * h
        for i, do_step, c in steps:
            status = do_step(c, t, h, 1)
            if status > 1:
                return LoopFailure(i, "fmi2DoStep", k, status)
    return None


def _address(function) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value


class NativeSegments:
    """The C side of a bound plan: ``cosim_run`` of cosim.c, one call per segment (in chunks).

    Parameters
    ----------
    library : ctypes.CDLL
        From :func:`load_library`.
    bound : BoundPlan

    It keeps references to every buffer it points into.
    """

    def __init__(self, library: ctypes.CDLL, bound: BoundPlan):
        self._run = library.cosim_run
        self._bound = bound
        self._components = (_Component * len(bound.components))()
        self._fmi3 = []
        for entry, c in zip(self._components, bound.components):
            if c.fmi_version == 3:  # the core calls fmi3_calls.c's adapters, which call the FMU
                adapter = _Fmi3Calls(c.instance, *(_address(f) for f in c.fmi3))
                self._fmi3.append(adapter)
                entry.get_real, entry.set_real, entry.do_step = (
                    _address(library.cosim_fmi3_get_real), _address(library.cosim_fmi3_set_real),
                    _address(library.cosim_fmi3_do_step))
                entry.instance = ctypes.addressof(adapter)
            else:
                entry.get_real, entry.set_real, entry.do_step = (_address(c.get_real), _address(c.set_real),
                                                                 _address(c.do_step))
                entry.instance = c.instance
            entry.n_state, entry.state_vr, entry.state_slot = c.n_state, ctypes.addressof(c.state_vr), c.state_slot
            entry.n_feedthrough, entry.feedthrough_vr = c.n_feedthrough, ctypes.addressof(c.feedthrough_vr)
            entry.feedthrough_slot = c.feedthrough_slot
            entry.n_inputs, entry.input_vr = c.n_inputs, ctypes.addressof(c.input_vr)
            entry.input_slot, entry.input = ctypes.addressof(c.input_slot), ctypes.addressof(c.input)
        plan = bound.plan
        self._plan = _Plan(ctypes.addressof(self._components), len(bound.components), ctypes.addressof(bound.slots),
                           plan.start_time, plan.step_size)

    def __call__(self, k_begin: int, k_end: int, n_steps: int, rows: np.ndarray) -> LoopFailure | None:
        """Run communication points ``k_begin .. k_end - 1`` into ``rows``; the failure, if a call failed.

        Parameters
        ----------
        k_begin, k_end : int
            The segment (no event inside it); ``k_end <= n_steps + 1``.
        n_steps : int
            Last communication point of the run (no step after it).
        rows : numpy.ndarray
            C-contiguous float64 array of shape ``(n_steps + 1, width)``.
        """
        width = self._bound.width
        if rows.dtype != np.float64 or not rows.flags.c_contiguous or rows.shape != (n_steps + 1, width):
            raise ValueError(f"rows must be a C-contiguous float64 array of shape {(n_steps + 1, width)}")
        if not 0 <= k_begin <= k_end <= n_steps + 1:
            raise ValueError(f"segment {k_begin}..{k_end} outside 0..{n_steps + 1}")
        failure = _Failure()
        record = ctypes.addressof(self._bound.record)
        for start in range(k_begin, k_end, CHUNK):
            stop = min(start + CHUNK, k_end)
            if self._run(ctypes.byref(self._plan), start, stop, n_steps, record, width, rows.ctypes.data,
                         ctypes.byref(failure)) > 1:
                return LoopFailure(failure.component, CALLS[failure.call], failure.k, failure.status)
        return None
