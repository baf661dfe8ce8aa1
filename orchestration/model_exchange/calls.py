"""The C side of model exchange mirrored in ctypes (``orchestration/core/me_step.h``, ``me_cvode.h``,
``fmi3_calls.c``), FMPy's SUNDIALS functions for the C loop's CVODE, and the steppers' FMI calls on an FMI 2.0
or FMI 3.0 instance (:class:`_Fmi2MeCalls`, :class:`_Fmi3MeCalls`)."""

from __future__ import annotations

import ctypes
from typing import Any

BISECTION_TOLERANCE = 1e-10
"""[s] Width of the bracket a state event is located to by the fixed-step methods."""
MAX_LOGGED_EVENTS = 64
"""State events a C step keeps for the log between two drains (``me_step.h``)."""
SUNDIALS_MAJOR = 7
"""The SUNDIALS major version whose prototypes ``me_cvode.h`` declares."""


class MeState(ctypes.Structure):
    """``MeState`` of ``orchestration/core/me_step.h``."""

    _fields_ = [
        ("component", ctypes.c_void_p),
        ("get_real", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("set_time", ctypes.c_void_p),
        ("set_states", ctypes.c_void_p), ("get_states", ctypes.c_void_p), ("get_derivatives", ctypes.c_void_p),
        ("get_indicators", ctypes.c_void_p), ("completed_step", ctypes.c_void_p),
        ("enter_event_mode", ctypes.c_void_p), ("new_discrete_states", ctypes.c_void_p),
        ("enter_continuous_mode", ctypes.c_void_p),
        ("method", ctypes.c_int), ("step", ctypes.c_double),
        ("nx", ctypes.c_size_t), ("nz", ctypes.c_size_t),
        ("x", ctypes.c_void_p), ("work", ctypes.c_void_p), ("z", ctypes.c_void_p), ("z_new", ctypes.c_void_p),
        ("feedthrough", ctypes.c_int), ("time", ctypes.c_double),
        ("in_event_mode", ctypes.c_int), ("pending", ctypes.c_int), ("terminated", ctypes.c_int),
        ("next_defined", ctypes.c_int), ("next_time", ctypes.c_double),
        ("n_events", ctypes.c_size_t), ("event_times", ctypes.c_double * MAX_LOGGED_EVENTS),
        ("cvode", ctypes.c_void_p),
    ]


_SUNDIALS_FUNCTIONS = (
    ("SUNContext_Create", "core"), ("SUNContext_Free", "core"), ("N_VNew_Serial", "nvecserial"),
    ("N_VDestroy", "core"), ("N_VGetArrayPointer", "core"), ("SUNDenseMatrix", "sunmatrixdense"),
    ("SUNMatDestroy", "core"), ("SUNLinSol_Dense", "sunlinsoldense"), ("SUNLinSolFree", "core"),
    ("CVodeCreate", "cvode"), ("CVodeInit", "cvode"), ("CVodeSVtolerances", "cvode"), ("CVodeRootInit", "cvode"),
    ("CVodeSetLinearSolver", "cvode"), ("CVodeSetMaxStep", "cvode"), ("CVodeSetMaxNumSteps", "cvode"),
    ("CVodeSetNoInactiveRootWarn", "cvode"), ("CVodeSetUserData", "cvode"), ("CVode", "cvode"),
    ("CVodeGetRootInfo", "cvode"), ("CVodeReInit", "cvode"), ("CVodeFree", "cvode"))
"""``MeSundials`` of me_cvode.h in its order, each function with the FMPy SUNDIALS library it is taken from
(``fmpy.sundials.libraries.sundials_<library>``: the one FMPy's own wrapper calls it in)."""


class MeSundials(ctypes.Structure):
    """``MeSundials`` of ``orchestration/core/me_cvode.h``: SUNDIALS 7's functions, as addresses."""

    _fields_ = [(name, ctypes.c_void_p) for name, _ in _SUNDIALS_FUNCTIONS]


class MeCvode(ctypes.Structure):
    """``MeCvode`` of ``orchestration/core/me_cvode.h``."""

    _fields_ = [
        ("sun", ctypes.c_void_p), ("get_nominals", ctypes.c_void_p), ("nominals_instance", ctypes.c_void_p),
        ("rtol", ctypes.c_double), ("max_step", ctypes.c_double),
        ("n_inputs", ctypes.c_size_t), ("input_vr", ctypes.c_void_p), ("inputs", ctypes.c_void_p),
        ("roots", ctypes.c_void_p), ("have_inputs", ctypes.c_int), ("flag", ctypes.c_int),
        ("flag_time", ctypes.c_double),
        ("context", ctypes.c_void_p), ("mem", ctypes.c_void_p), ("y", ctypes.c_void_p), ("abstol", ctypes.c_void_p),
        ("matrix", ctypes.c_void_p), ("solver", ctypes.c_void_p),
    ]


def load_sundials() -> tuple[MeSundials | None, str]:
    """FMPy's SUNDIALS functions for the C loop's CVODE, or None and the reason they are not available.

    The libraries are those FMPy loads (``fmpy.sundials.libraries``: ``sundials_core`` first, then the serial
    vector, the dense matrix and linear solver, CVODE); they are used only if ``SUNDIALSGetVersionNumber``
    reports major version :data:`SUNDIALS_MAJOR`, the version whose prototypes ``me_cvode.h`` declares.
    """
    try:
        from fmpy.sundials import libraries
    except Exception as exc:  # noqa: BLE001 (OSError of a library, FMPy's bare Exception of its version check)
        return None, f"FMPy's SUNDIALS libraries do not load ({type(exc).__name__}: {exc})"
    try:
        get_version = libraries.sundials_core.SUNDIALSGetVersionNumber
        addresses = {name: _address(getattr(getattr(libraries, f"sundials_{library}"), name))
                     for name, library in _SUNDIALS_FUNCTIONS}
    except AttributeError as exc:
        return None, f"FMPy's SUNDIALS libraries lack a function the C loop calls ({exc})"
    version = ctypes.CFUNCTYPE(ctypes.c_int, *[ctypes.POINTER(ctypes.c_int)] * 3, ctypes.c_char_p,
                               ctypes.c_int)(_address(get_version))
    major, minor, patch, label = ctypes.c_int(), ctypes.c_int(), ctypes.c_int(), ctypes.create_string_buffer(16)
    if version(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(patch), label, len(label)) != 0:
        return None, "FMPy's SUNDIALSGetVersionNumber failed"
    if major.value != SUNDIALS_MAJOR:
        return None, (f"FMPy's SUNDIALS is version {major.value}.{minor.value}.{patch.value}, not "
                      f"{SUNDIALS_MAJOR}.x (the C loop's prototypes)")
    return MeSundials(**addresses), ""


def _declare(library: ctypes.CDLL) -> None:
    """The prototypes of me_step.h's entry points (the loop calls them through pointers; a caller in Python
    needs them declared)."""
    vrs, values = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double)
    for name in ("me_get_real", "me_set_real"):
        function = getattr(library, name)
        function.argtypes = [ctypes.c_void_p, vrs, ctypes.c_size_t, values]
        function.restype = ctypes.c_int
    library.me_do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    library.me_do_step.restype = ctypes.c_int


def _has_feedthrough(description: Any) -> bool:
    """Whether an output of the FMU depends directly on an input (one that declares no ``dependencies``
    depends on every input, the standard's default), as ``plan._depends_on_inputs`` reads it: the loop
    reads such an output after it sets the component's inputs, and the others before."""
    if not any(v.causality == "input" for v in description.modelVariables):
        return False
    return any(u.dependencies is None or any(d.causality == "input" for d in u.dependencies)
               for u in description.outputs)


def _real_inputs(description: Any) -> list[int]:
    """The value references of the FMU's real (FMI 2.0 Real, FMI 3.0 Float64) inputs: CVODE is re-initialized
    where their held values change."""
    return [v.valueReference for v in description.modelVariables
            if v.causality == "input" and v.type in ("Real", "Float64")]


def _address(function) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value


class _MeFmi3(ctypes.Structure):
    """``MeFmi3`` of ``orchestration/core/fmi3_calls.c``: an FMI 3.0 ME instance and its calls, behind the
    stepper's FMI 2.0-shaped ones."""

    _fields_ = [("instance", ctypes.c_void_p)] + [(name, ctypes.c_void_p) for name in (
        "get_float64", "set_float64", "set_time", "set_continuous_states", "get_continuous_states",
        "get_continuous_state_derivatives", "get_event_indicators", "completed_integrator_step", "enter_event_mode",
        "update_discrete_states", "enter_continuous_time_mode")]


_FMI3_FUNCTIONS = {
    "get_float64": "fmi3GetFloat64", "set_float64": "fmi3SetFloat64", "set_time": "fmi3SetTime",
    "set_continuous_states": "fmi3SetContinuousStates", "get_continuous_states": "fmi3GetContinuousStates",
    "get_continuous_state_derivatives": "fmi3GetContinuousStateDerivatives",
    "get_event_indicators": "fmi3GetEventIndicators", "completed_integrator_step": "fmi3CompletedIntegratorStep",
    "enter_event_mode": "fmi3EnterEventMode", "update_discrete_states": "fmi3UpdateDiscreteStates",
    "enter_continuous_time_mode": "fmi3EnterContinuousTimeMode"}
"""The function of the FMU behind each field of :class:`_MeFmi3`."""

_STEPPER_FIELDS = ("get_real", "set_real", "set_time", "set_states", "get_states", "get_derivatives",
                   "get_indicators", "completed_step", "enter_event_mode", "new_discrete_states",
                   "enter_continuous_mode")
"""The function pointers of ``MeState`` (me_step.h), in their order."""

_FMI2_FUNCTIONS = dict(zip(_STEPPER_FIELDS, (
    "fmi2GetReal", "fmi2SetReal", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetContinuousStates",
    "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2CompletedIntegratorStep", "fmi2EnterEventMode",
    "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode")))
"""The FMI 2.0 function each ``MeState`` pointer is, for an FMI 2.0 instance."""


class _Fmi2MeCalls:
    """The stepper's calls (``MeState``'s shapes, me_step.h) on an FMI 2.0 instance: the FMU's own functions.

    Every call takes the instance first and returns the fmi2Status; ``completed_step(instance, no_set_prior,
    enter, terminate)`` writes the ``ctypes.c_int`` ``enter`` and ``terminate``, ``new_discrete_states(instance,
    info)`` the :class:`fmpy.fmi2.fmi2EventInfo` ``info`` (me_step.h's MeEventInfo).
    """

    def __init__(self, raw: Any):
        for field in ("get_real", "set_real", "set_time", "set_states", "get_states", "get_derivatives",
                      "get_indicators", "enter_event_mode", "enter_continuous_mode"):
            setattr(self, field, getattr(raw, _FMI2_FUNCTIONS[field]))
        self._completed, self._new_discrete_states = raw.fmi2CompletedIntegratorStep, raw.fmi2NewDiscreteStates

    def completed_step(self, instance, no_set_prior: int, enter: ctypes.c_int, terminate: ctypes.c_int) -> int:
        return self._completed(instance, no_set_prior, ctypes.byref(enter), ctypes.byref(terminate))

    def new_discrete_states(self, instance, info) -> int:
        return self._new_discrete_states(instance, ctypes.byref(info))


class _Fmi3MeCalls:
    """The same calls on an FMI 3.0 instance: the ``me_fmi3_*`` adapters of ``fmi3_calls.c``, call for call.

    ``fmi3GetFloat64``/``fmi3SetFloat64`` with as many values as value references, ``fmi3CompletedIntegratorStep``
    with its fmi3Boolean out-arguments copied into ``enter`` and ``terminate``, ``fmi3UpdateDiscreteStates`` with
    its six out-arguments copied into ``info``; the other calls have the FMI 2.0 shapes already.
    """

    def __init__(self, raw: Any):
        self.set_time, self.set_states = raw.fmi3SetTime, raw.fmi3SetContinuousStates
        self.get_states, self.get_derivatives = raw.fmi3GetContinuousStates, raw.fmi3GetContinuousStateDerivatives
        self.get_indicators, self.enter_event_mode = raw.fmi3GetEventIndicators, raw.fmi3EnterEventMode
        self.enter_continuous_mode = raw.fmi3EnterContinuousTimeMode
        self._get, self._set = raw.fmi3GetFloat64, raw.fmi3SetFloat64
        self._completed, self._update = raw.fmi3CompletedIntegratorStep, raw.fmi3UpdateDiscreteStates
        self._bools = [ctypes.c_bool() for _ in range(5)]
        self._next = ctypes.c_double()

    def get_real(self, instance, vr, n, values) -> int:
        return self._get(instance, vr, n, values, n)

    def set_real(self, instance, vr, n, values) -> int:
        return self._set(instance, vr, n, values, n)

    def completed_step(self, instance, no_set_prior: int, enter: ctypes.c_int, terminate: ctypes.c_int) -> int:
        enter_b, terminate_b = self._bools[0], self._bools[1]
        enter_b.value = terminate_b.value = False
        status = self._completed(instance, bool(no_set_prior), ctypes.byref(enter_b), ctypes.byref(terminate_b))
        enter.value, terminate.value = int(enter_b.value), int(terminate_b.value)
        return status

    def new_discrete_states(self, instance, info) -> int:
        for flag in self._bools:
            flag.value = False
        self._next.value = 0.0
        status = self._update(instance, *(ctypes.byref(flag) for flag in self._bools), ctypes.byref(self._next))
        needed, terminate, nominals, values, defined = (int(flag.value) for flag in self._bools)
        info.newDiscreteStatesNeeded, info.terminateSimulation = needed, terminate
        info.nominalsOfContinuousStatesChanged, info.valuesOfContinuousStatesChanged = nominals, values
        info.nextEventTimeDefined, info.nextEventTime = defined, self._next.value
        return status
