"""Model exchange: an FMI 2.0 or 3.0 ME instance integrated between communication points, driven like a CS slave.

A scenario component with ``interface = "me"`` (default: CS where the FMU has it, else ME) is integrated
from t_k to t_k + h with the inputs the loop set at t_k held, by ``solver = { method, step, rtol }``:

- ``"rk4"`` (the default) and ``"euler"``: fixed steps of at most ``step`` [s] (default: the communication
  step / 10), equal within each event-free stretch so that they land exactly on t_k + h and on every time
  event; a state event (an event indicator changing sign over a step) is located by bisection on the
  method's own step from the step's start, to 1e-10 s, and handled just after the crossing.  In the C loop
  these run in ``orchestration/core/me_step.c``; in the Python loop in :class:`PythonStepper`, the same
  algorithm in the same floating-point order (the oracle for the C code).
- ``"cvode"``: SUNDIALS CVODE (BDF, dense Newton, root finding on the event indicators), relative tolerance
  ``rtol`` (default 1e-8), absolute tolerances ``rtol`` times the states' nominals, maximum step ``step``
  (default: the communication step).  It is FMPy's SUNDIALS 7 (the binaries in ``fmpy/sundials/<platform>/``):
  the C loop calls them from ``orchestration/core/me_cvode.c`` through the functions :func:`load_sundials`
  resolves, the Python loop through :class:`fmpy.sundials.CVodeSolver`, with the same calls in the same order,
  so both give the same numbers.  Where those libraries do not load, or are not of SUNDIALS 7, a scenario
  with a CVODE component runs in the Python loop, with one warning (:func:`needs_python_loop`).

Events: the event iteration (``fmi2NewDiscreteStates`` until no new one is needed) runs at the start of a
step when the instance is still in event mode (after ``fmi2ExitInitializationMode``, so that the initial
event samples the inputs the loop set at t0, as a CS step samples them), when a scenario event set a value
(it enters event mode first), when a time event (``nextEventTime``) is due at t_k; within the step at each
time event, at each state event, and when ``fmi2CompletedIntegratorStep`` asks for it.  A discrete block
thus samples at its own Ts through time events, as it does inside a CS step.  ``terminateSimulation``
ends the run: the step returns fmi2Discard, which the loop reports as a failed step.  Each state event
is logged (INFO) with its time.

An FMI 3.0 ME FMU runs the same algorithm through the FMI 3.0 calls of the same meaning
(``fmi3UpdateDiscreteStates`` for ``fmi2NewDiscreteStates``, ``fmi3GetContinuousStateDerivatives``, the
experiment's times given to ``fmi3EnterInitializationMode``), adapted to the FMI 2.0 shapes the steppers call.
"""

from __future__ import annotations

import ctypes
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from tcpa_fmi.orchestration.errors import ScenarioError

logger = logging.getLogger(__name__)

METHODS = ("rk4", "euler", "cvode")
FIXED_STEP_METHODS = ("rk4", "euler")
DEFAULT_METHOD = "rk4"
DEFAULT_STEP_DIVISOR = 10
"""Default solver step: the communication step divided by this."""
DEFAULT_RTOL = 1e-8
"""Default relative tolerance of CVODE (FMPy's ``simulate_fmu`` default is 1e-4)."""
BISECTION_TOLERANCE = 1e-10
"""[s] Width of the bracket a state event is located to by the fixed-step methods."""
MAX_LOGGED_EVENTS = 64
"""State events a C step keeps for the log between two drains (``me_step.h``)."""

_METHOD_CODES = {"euler": 0, "rk4": 1, "cvode": 2}
SUNDIALS_MAJOR = 7
"""The SUNDIALS major version whose prototypes ``me_cvode.h`` declares."""


@dataclass(frozen=True)
class Solver:
    """The ``solver`` table of a model-exchange component."""

    method: str = DEFAULT_METHOD
    step: float | None = None
    """[s] Fixed step (rk4, euler) or maximum step (cvode); None: the default of the scenario's step."""
    rtol: float | None = None
    """CVODE's relative tolerance; None: :data:`DEFAULT_RTOL`."""

    def fixed_step(self, communication_step: float) -> float:
        """[s] The integration step used with a communication step ``communication_step`` [s]."""
        return self.step if self.step is not None else communication_step / DEFAULT_STEP_DIVISOR

    @property
    def relative_tolerance(self) -> float:
        return self.rtol if self.rtol is not None else DEFAULT_RTOL


def parse_solver(path: Path, name: str, table: Any, interface: str | None) -> Solver | None:
    """The ``solver`` table of the scenario component ``name`` (None when it gives none: the defaults).

    Raises
    ------
    ScenarioError
        Naming the file, the field and the value.
    """
    prefix = f"components.{name}.solver"
    if table is None:
        return None
    if interface == "cs":
        raise ScenarioError(path, prefix, table, 'a solver is for interface = "me" only')
    if not isinstance(table, dict):
        raise ScenarioError(path, prefix, table, "must be a table { method = ..., step = ..., rtol = ... }")
    for key in table:
        if key not in ("method", "step", "rtol"):
            raise ScenarioError(path, f"{prefix}.{key}", table[key], "unknown field (allowed here: method, step, rtol)")
    method = table.get("method", DEFAULT_METHOD)
    if method not in METHODS:
        raise ScenarioError(path, f"{prefix}.method", method, f"must be one of {', '.join(METHODS)}")
    numbers = {}
    for key in ("step", "rtol"):
        value = table.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or not math.isfinite(value) or value <= 0):
            raise ScenarioError(path, f"{prefix}.{key}", value, "must be a positive number")
        numbers[key] = None if value is None else float(value)
    if numbers["rtol"] is not None and method != "cvode":
        raise ScenarioError(path, f"{prefix}.rtol", numbers["rtol"],
                            f"rtol is CVODE's; method {method!r} is fixed-step (give step)")
    return Solver(method, numbers["step"], numbers["rtol"])


def me_components(scenario: Any, interfaces: dict[str, Any], choose) -> dict[str, Solver]:
    """Component name -> its :class:`Solver`, for the components of ``scenario`` that run model exchange.

    Parameters
    ----------
    scenario : Scenario
    interfaces : dict
        Component name -> its FMU's ``FmuInterface`` (:mod:`tcpa_fmi.orchestration.fmu_interface`).
    choose : callable
        ``choose(interface, asked, where) -> "cs" | "me"`` (``fmu_interface.choose_interface``).

    Raises
    ------
    ScenarioError
        For a solver on a co-simulation component.
    """
    out = {}
    for name, component in scenario.components.items():
        interface = interfaces[name]
        chosen = choose(interface, component.interface, f"components.{name}")
        if chosen != "me":
            if component.solver is not None:
                raise ScenarioError(scenario.path, f"components.{name}.solver", component.solver.method,
                                    f"{interface.label} runs co-simulation (it has it; interface = \"me\" to "
                                    f"integrate it here)")
            continue
        out[name] = component.solver if component.solver is not None else Solver()
    return out


def needs_python_loop(scenario: Any, solvers: dict[str, Solver]) -> bool:
    """Whether a scenario asked to run in the C loop must run in the Python loop: a CVODE component where
    FMPy's SUNDIALS 7 libraries do not load for the C loop (:func:`load_sundials`).  Logs one warning saying so."""
    cvode = [name for name, solver in solvers.items() if solver.method == "cvode"]
    if not cvode:
        return False
    functions, reason = load_sundials()
    if functions is not None:
        return False
    logger.warning("%s: components %s use solver method \"cvode\", and %s: the scenario runs in the Python loop, "
                   "with FMPy's CVODE wrapper (rk4 and euler run in the C loop)", scenario.id, ", ".join(cvode), reason)
    return True


def log_state_events(slaves) -> None:
    """Log the state events the C stepper of each model-exchange slave among ``slaves`` recorded."""
    for slave in slaves:
        if isinstance(slave, MeSlave):
            slave.log_state_events()


# ---- the C side: me_step.h mirrored ------------------------------------------------------------------------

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


# ---- the slave -------------------------------------------------------------------------------------------

class MeSlave:
    """An FMPy ``FMU2Model`` or ``FMU3Model`` presented to the master as a co-simulation slave.

    The master's lifecycle calls (reset, setupExperiment or the FMI 3.0 enterInitializationMode, initialization,
    setters, terminate, free) go to the model, in its FMI version; ``dll.fmi2GetReal/fmi2SetReal/fmi2DoStep``
    and ``component`` are what the loop calls, FMI 2.0-shaped for both versions: the C functions of
    ``me_step.c`` on an :class:`MeState` (``library`` given, the C loop), else Python functions of a
    :class:`PythonStepper` (the Python loop).  The stepper reaches an FMI 2.0 model through its own functions
    and an FMI 3.0 one through adapters to the same shapes (``fmi3_calls.c``, :class:`_Fmi3MeCalls`).

    Parameters
    ----------
    model : fmpy.fmi2.FMU2Model or fmpy.fmi3.FMU3Model
        Instantiated.
    description : fmpy.model_description.ModelDescription
    solver : Solver
    step_size : float
        [s] The scenario's communication step.
    name : str
        The scenario's component name (for the log).
    library : ctypes.CDLL, optional
        The loop library (``orchestration/native_loop``), for the C loop.
    feedthrough : bool, optional
        False when the scenario component says ``feedthrough = false`` (its outputs depend on no input).
    """

    def __init__(self, model: Any, description: Any, solver: Solver, step_size: float, name: str,
                 library: ctypes.CDLL | None = None, feedthrough: bool = True):
        self.model, self.description, self.solver, self.name = model, description, solver, name
        self._initialized = False
        self.feedthrough = int(feedthrough and _has_feedthrough(description))
        self.nx = description.numberOfContinuousStates
        self.nz = description.numberOfEventIndicators
        self.step_size = step_size
        raw = model.dll
        self.fmi_version = 3 if str(description.fmiVersion).startswith("3") else 2
        """The FMU's FMI version (the master's lifecycle calls are of that version)."""
        self.calls = _Fmi3MeCalls(raw) if self.fmi_version == 3 else _Fmi2MeCalls(raw)
        self._free_cvode = lambda: None
        if library is not None:
            self.state = MeState()
            s = self.state
            if self.fmi_version == 3:  # the stepper calls fmi3_calls.c's adapters on an MeFmi3
                self._fmi3 = _MeFmi3(instance=model.component,
                                     **{field: _address(getattr(raw, function))
                                        for field, function in _FMI3_FUNCTIONS.items()})
                s.component = ctypes.addressof(self._fmi3)
                for field in _STEPPER_FIELDS:
                    setattr(s, field, _address(getattr(library, f"me_fmi3_{field}")))
            else:
                s.component = model.component
                for field, function in _FMI2_FUNCTIONS.items():
                    setattr(s, field, _address(getattr(raw, function)))
            s.method, s.step = _METHOD_CODES[solver.method], solver.fixed_step(step_size)
            s.nx, s.nz = self.nx, self.nz
            s.feedthrough = self.feedthrough
            if solver.method == "cvode":
                self._attach_cvode(library, raw)
            library.me_due_events.argtypes, library.me_due_events.restype = [ctypes.c_void_p], ctypes.c_int
            self._due_events = lambda: library.me_due_events(ctypes.addressof(s))
            self._buffers = [(ctypes.c_double * max(n, 1))() for n in (self.nx, 8 * self.nx + self.nz, self.nz, self.nz)]
            s.x, s.work, s.z, s.z_new = (ctypes.addressof(b) for b in self._buffers)
            self.stepper = None
            _declare(library)
            self.dll = SimpleNamespace(fmi2GetReal=library.me_get_real, fmi2SetReal=library.me_set_real,
                                       fmi2DoStep=library.me_do_step)
            self.component = ctypes.addressof(s)
        else:
            self.state = None
            self.stepper = PythonStepper(self)
            self._due_events = self.stepper.due_events
            self.dll = SimpleNamespace(fmi2GetReal=self.calls.get_real, fmi2SetReal=self.stepper.set_real,
                                       fmi2DoStep=self.stepper.do_step)
            self.component = model.component

    def _attach_cvode(self, library: ctypes.CDLL, raw: Any) -> None:
        """The C loop's CVODE of this component (``MeCvode``, me_cvode.h): FMPy's SUNDIALS functions, the
        tolerances and maximum step of :class:`fmpy.sundials.CVodeSolver` in the Python loop, the inputs whose
        change re-initializes it, its buffers.  SUNDIALS' objects are made at its first step of a run."""
        functions, reason = load_sundials()
        if functions is None:
            raise ValueError(f"{self.name}: solver method 'cvode' cannot run in the C loop: {reason}")
        inputs = _real_inputs(self.description)
        self._cvode_buffers = (functions, (ctypes.c_uint * max(len(inputs), 1))(*inputs),
                               (ctypes.c_double * max(2 * len(inputs), 1))(), (ctypes.c_int * max(self.nz, 1))())
        nominals = f"fmi{self.fmi_version}GetNominalsOfContinuousStates"
        self.cvode = MeCvode(sun=ctypes.addressof(functions), get_nominals=_address(getattr(raw, nominals)),
                             nominals_instance=self.model.component, rtol=self.solver.relative_tolerance,
                             max_step=self.solver.step or self.step_size, n_inputs=len(inputs),
                             **dict(zip(("input_vr", "inputs", "roots"),
                                        (ctypes.addressof(b) for b in self._cvode_buffers[1:]))))
        self.state.cvode = ctypes.addressof(self.cvode)
        library.me_cvode_free.argtypes, library.me_cvode_free.restype = [ctypes.c_void_p], None
        self._free_cvode = lambda: library.me_cvode_free(ctypes.addressof(self.state))

    # the flags both steppers read
    def _flags(self, **values: Any) -> None:
        target = self.state if self.state is not None else self.stepper
        for key, value in values.items():
            setattr(target, key, value)

    def _flag(self, key: str) -> Any:
        return getattr(self.state if self.state is not None else self.stepper, key)

    # -- the master's lifecycle calls ---------------------------------------------------------------------

    def reset(self):
        self._initialized = False
        self._flags(in_event_mode=0, pending=0, terminated=0, next_defined=0, next_time=0.0)
        if self.stepper is not None:
            self.stepper.restart()
        self._free_cvode()
        return self.model.reset()

    def setupExperiment(self, tolerance=None, startTime=0.0, stopTime=None):
        self._flags(time=float(startTime))
        return self.model.setupExperiment(tolerance=tolerance, startTime=startTime, stopTime=stopTime)

    def enterInitializationMode(self, tolerance=None, startTime=0.0, stopTime=None):
        """FMI 2.0: the model's (its times came with setupExperiment); FMI 3.0: the experiment's times come here."""
        if self.fmi_version == 2:
            return self.model.enterInitializationMode()
        self._flags(time=float(startTime))
        return self.model.enterInitializationMode(tolerance=tolerance, startTime=startTime, stopTime=stopTime)

    def exitInitializationMode(self):
        status = self.model.exitInitializationMode()
        self._initialized = True
        # ME: event mode now; the initial event iteration runs with the inputs the loop sets at t0
        self._flags(in_event_mode=1, pending=1, terminated=0, next_defined=0)
        if self.stepper is not None:
            self.stepper.restart()
        self._free_cvode()
        if not self.feedthrough:  # the loop reads its outputs before it sets its inputs: iterate now
            self._check(self._due_events(), "the initial event iteration")
        return status

    def _check(self, status: int, what: str) -> None:
        if status > 1:
            from fmpy.fmi1 import FMICallException

            raise FMICallException(function=f"{self.name}: {what}", status=status)

    def _event_set(self, setter: str, vr, values):
        if not self._initialized:  # a start value
            return getattr(self.model, setter)(vr, values)
        if not self._flag("in_event_mode"):
            self.model.enterEventMode()
            self._flags(in_event_mode=1)
        self._flags(pending=1)
        status = getattr(self.model, setter)(vr, values)
        if not self.feedthrough:  # the loop reads its outputs before its SetReal of inputs at this point
            self._check(self._due_events(), "the event iteration after a scenario event")
        return status

    def setReal(self, vr, values):
        return self._event_set("setReal", vr, values)

    def setInteger(self, vr, values):
        return self._event_set("setInteger", vr, values)

    def setFloat64(self, vr, values):
        return self._event_set("setFloat64", vr, values)

    def setFloat32(self, vr, values):
        return self._event_set("setFloat32", vr, values)

    def setInt32(self, vr, values):
        return self._event_set("setInt32", vr, values)

    def setBoolean(self, vr, values):
        return self._event_set("setBoolean", vr, values)

    def setString(self, vr, values):
        return self._event_set("setString", vr, values)

    def freeInstance(self):
        self._free_cvode()  # SUNDIALS' objects of the C loop's CVODE, before the instance they call
        return self.model.freeInstance()

    def __getattr__(self, attribute: str) -> Any:
        # setupExperiment, enterInitializationMode, getReal, terminate, freeInstance, ...: the model's own
        return getattr(self.model, attribute)

    def log_state_events(self) -> None:
        """Log (INFO) the state events the C stepper recorded since the last call, with their times; and (ERROR)
        a CVODE failure, with CVODE's return flag."""
        if self.state is not None and self.state.cvode and self.cvode.flag:
            logger.error("%s: CVODE step at t = %g s failed: CVODE returned %d", self.name, self.cvode.flag_time,
                         self.cvode.flag)
            self.cvode.flag = 0
        if self.state is None or not self.state.n_events:
            return
        n = self.state.n_events
        for i in range(min(n, MAX_LOGGED_EVENTS)):
            logger.info("%s: state event at t = %.12g s", self.name, self.state.event_times[i])
        if n > MAX_LOGGED_EVENTS:
            logger.info("%s: %d more state events in the same segment", self.name, n - MAX_LOGGED_EVENTS)
        self.state.n_events = 0


class _NoInput:
    """The ``input`` FMPy's CVodeSolver applies in its root function: the loop holds the inputs itself."""

    @staticmethod
    def apply(time, continuous=True, discrete=True, after_event=False):
        return None


class PythonStepper:
    """The step of an ME component in the Python loop: ``me_step.c``'s algorithm for rk4 and euler, and CVODE.

    ``do_step(component, t, h, no_set_state_prior)`` has the signature of ``fmi2DoStep`` and returns an
    fmi2Status.
    """

    def __init__(self, slave: MeSlave):
        self.slave = slave
        self.model, self.calls, self.c = slave.model, slave.calls, slave.model.component
        self.nx, self.nz = slave.nx, slave.nz
        self.method = slave.solver.method
        self.h_fixed = slave.solver.fixed_step(slave.step_size)
        self.x = np.zeros(max(self.nx, 1))
        self.z = np.zeros(max(self.nz, 1))
        self.z_new = np.zeros(max(self.nz, 1))
        self._dx = np.zeros(max(self.nx, 1))
        self._px = self._dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self.in_event_mode = self.pending = self.terminated = self.next_defined = 0
        self.next_time = self.time = 0.0
        self.cvode = None
        self._last_inputs: bytes | None = None
        self._info = None

    def due_events(self) -> int:
        """me_step.c's me_due_events."""
        if self.pending or self.in_event_mode or (self.next_defined and self.next_time <= self.time + 1e-9 * self.h_fixed):
            return self._event_iteration(self.time)
        return 0

    def set_real(self, component, vr, n, values) -> int:
        """me_step.c's me_set_real: the inputs set, then the events due at this point."""
        worst = self.calls.set_real(self.c, vr, n, values)
        if worst > 1 or self.terminated:
            return worst
        return max(worst, self.due_events())

    def restart(self) -> None:
        self.cvode = None
        self._last_inputs = None

    # -- the FMU's calls, statuses returned ----------------------------------------------------------------

    def _pointer(self, array: np.ndarray):
        return array.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def _derivatives(self, t: float, x: np.ndarray) -> tuple[int, np.ndarray]:
        worst = self.calls.set_time(self.c, t)
        if worst > 1:
            return worst, x
        status = self.calls.set_states(self.c, self._pointer(x), self.nx)
        worst = max(worst, status)
        if status > 1:
            return worst, x
        dx = np.empty(self.nx)
        status = self.calls.get_derivatives(self.c, self._pointer(dx), self.nx)
        return max(worst, status), dx

    def _method_step(self, t: float, x: np.ndarray, dt: float) -> tuple[int, np.ndarray]:
        """One step of the method from (t, x) over dt: the arithmetic of me_step.c's method_step."""
        if self.method == "euler":
            status, k1 = self._derivatives(t, x)
            return status, x + dt * k1
        half = 0.5 * dt
        s1, k1 = self._derivatives(t, x)
        if s1 > 1:
            return s1, x
        s2, k2 = self._derivatives(t + half, x + half * k1)
        if s2 > 1:
            return s2, x
        s3, k3 = self._derivatives(t + half, x + half * k2)
        if s3 > 1:
            return s3, x
        s4, k4 = self._derivatives(t + dt, x + dt * k3)
        if s4 > 1:
            return s4, x
        return max(s1, s2, s3, s4), x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def _set_point(self, t: float, x: np.ndarray) -> int:
        worst = self.calls.set_time(self.c, t)
        if worst <= 1 and self.nx:
            worst = max(worst, self.calls.set_states(self.c, self._pointer(x), self.nx))
        return worst

    def _indicators(self, z: np.ndarray) -> int:
        return self.calls.get_indicators(self.c, self._pointer(z), self.nz) if self.nz else 0

    def _event_at(self, t: float) -> int:
        """The event iteration at ``t``, then the event indicators after it (into ``z``); the worst status."""
        status = self._event_iteration(t)
        return status if status > 1 else max(status, self._indicators(self.z))

    def _event_iteration(self, t: float) -> int:
        from fmpy.fmi2 import fmi2EventInfo

        worst = self.calls.set_time(self.c, t)
        if worst > 1:
            return worst
        if not self.in_event_mode:
            worst = max(worst, self.calls.enter_event_mode(self.c))
            if worst > 1:
                return worst
            self.in_event_mode = 1
        info = fmi2EventInfo()
        info.newDiscreteStatesNeeded = 1
        while info.newDiscreteStatesNeeded:
            status = self.calls.new_discrete_states(self.c, info)
            worst = max(worst, status)
            if status > 1:
                return worst
            if info.terminateSimulation:
                self.terminated = 1
                return 2
        worst = max(worst, self.calls.enter_continuous_mode(self.c))
        self.in_event_mode = 0
        self.pending = 0
        self.next_defined = int(bool(info.nextEventTimeDefined))
        self.next_time = float(info.nextEventTime)
        if self.nx:
            worst = max(worst, self.calls.get_states(self.c, self._pointer(self.x), self.nx))
        if self.cvode is not None:
            self.cvode.reset(t)
        return worst

    def _completed(self) -> tuple[int, bool]:
        enter, terminate = ctypes.c_int(0), ctypes.c_int(0)
        status = self.calls.completed_step(self.c, 1, enter, terminate)
        if terminate.value:
            self.terminated = 1
            return 2, False
        return status, bool(enter.value)

    # -- the step ------------------------------------------------------------------------------------------

    def do_step(self, component, t: float, h: float, no_set_state_prior) -> int:
        if self.terminated:
            return 2
        t_end = t + h
        eps = 1e-9 * h
        worst = 0
        if self.pending or self.in_event_mode or (self.next_defined and self.next_time <= t + eps):
            worst = self._event_iteration(t)
            if worst > 1:
                return worst
        if self.nx:
            status = self.calls.get_states(self.c, self._pointer(self.x), self.nx)
            if status > 1:
                return status
        if self.method == "cvode":
            status = self._cvode_step(t, t_end, eps)
        else:
            status = self._fixed_steps(t, t_end, eps)
        return self._end_step(t_end, eps, max(worst, status))

    def _target(self, tc: float, t_end: float, eps: float) -> tuple[float, bool]:
        if self.next_defined and tc < self.next_time < t_end - eps:
            return self.next_time, True
        return t_end, False

    def _fixed_steps(self, t: float, t_end: float, eps: float) -> int:
        worst = self._indicators(self.z)
        if worst > 1:
            return worst
        tc, x = t, self.x.copy()
        while tc < t_end:
            target, time_event = self._target(tc, t_end, eps)
            if self.nx == 0 and self.nz == 0:
                status = self.calls.set_time(self.c, target)
                worst = max(worst, status)
                if status > 1:
                    return worst
                status, enter = self._completed()
                worst = max(worst, status)
                if status > 1:
                    return worst
                tc = target
                if time_event or enter:
                    status = self._event_iteration(tc)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                continue
            n = max(1, math.ceil((target - tc) / self.h_fixed - 1e-9))
            start, span = tc, target - tc
            state_event = False
            for i in range(1, n + 1):
                t1 = target if i == n else start + (i / n) * span
                status, x1 = self._method_step(tc, x, t1 - tc)
                worst = max(worst, status)
                if status > 1:
                    return worst
                status = self._set_point(t1, x1)
                worst = max(worst, status)
                if status > 1:
                    return worst
                status = self._indicators(self.z_new)
                worst = max(worst, status)
                if status > 1:
                    return worst
                if self.nz and np.any((self.z[:self.nz] > 0) != (self.z_new[:self.nz] > 0)):
                    status, t1, x1 = self._bisect(tc, x, t1, x1)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                    state_event = True
                status, enter = self._completed()
                worst = max(worst, status)
                if status > 1:
                    return worst
                tc, x = t1, x1
                if state_event or enter:
                    if state_event:
                        logger.info("%s: state event at t = %.12g s", self.slave.name, tc)
                    status = self._event_at(tc)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                    x = self.x.copy()
                    break
                self.z, self.z_new = self.z_new, self.z
            else:
                if time_event:
                    status = self._event_at(tc)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                    x = self.x.copy()
        self.x[:] = x
        return worst

    def _end_step(self, t_end: float, eps: float, worst: int) -> int:
        self.time = t_end
        if worst <= 1 and not self.slave.feedthrough and self.next_defined and self.next_time <= t_end + eps:
            worst = max(worst, self._event_iteration(t_end))
        return worst

    def _bisect(self, t0: float, x0: np.ndarray, t1: float, x1: np.ndarray) -> tuple[int, float, np.ndarray]:
        """The first time within BISECTION_TOLERANCE after the sign change of an indicator on (t0, t1], and the
        state there (one step of the method from (t0, x0)); the FMU left at that point."""
        a, b, xb, worst = t0, t1, x1, 0
        z_probe = np.zeros_like(self.z)
        while b - a > BISECTION_TOLERANCE:
            m = 0.5 * (a + b)
            status, xm = self._method_step(t0, x0, m - t0)
            worst = max(worst, status)
            if status > 1:
                return worst, b, xb
            status = max(self._set_point(m, xm), self._indicators(z_probe))
            worst = max(worst, status)
            if status > 1:
                return worst, b, xb
            if np.any((self.z[:self.nz] > 0) != (z_probe[:self.nz] > 0)):
                b, xb = m, xm
            else:
                a = m
        status = self._set_point(b, xb)
        return max(worst, status), b, xb

    def _cvode_step(self, t: float, t_end: float, eps: float) -> int:
        from fmpy.sundials import CVodeSolver

        model = self.model
        inputs = self._inputs_snapshot()
        if self.cvode is None:
            derivatives = model.getContinuousStateDerivatives if self.slave.fmi_version == 3 else model.getDerivatives
            self.cvode = CVodeSolver(nx=self.nx, nz=self.nz, get_x=model.getContinuousStates,
                                     set_x=model.setContinuousStates, get_dx=derivatives,
                                     get_z=model.getEventIndicators, get_nominals=model.getNominalsOfContinuousStates,
                                     set_time=model.setTime, input=_NoInput(), startTime=t,
                                     maxStep=self.slave.solver.step or self.slave.step_size,
                                     relativeTolerance=self.slave.solver.relative_tolerance, maxNumSteps=100000)
        elif inputs != self._last_inputs:
            self.cvode.reset(t)  # the held inputs jumped: the derivatives are discontinuous at t
        self._last_inputs = inputs
        worst, tc = 0, t
        try:
            while tc < t_end:
                target, time_event = self._target(tc, t_end, eps)
                state_event, _, tret = self.cvode.step(tc, target)
                model.setTime(tret)
                tc = target if not state_event else tret
                status, enter = self._completed()
                worst = max(worst, status)
                if status > 1:
                    return worst
                if state_event:
                    logger.info("%s: state event at t = %.12g s", self.slave.name, tc)
                if state_event or enter or (time_event and tc == target):
                    status = self._event_iteration(tc)  # resets CVODE at tc
                    worst = max(worst, status)
                    if status > 1:
                        return worst
        except Exception as exc:  # FMPy raises FMICallException / RuntimeError from CVODE's callbacks
            logger.error("%s: CVODE step from t = %g s failed: %s", self.slave.name, t, exc)
            return getattr(exc, "status", 3)
        return worst

    def _inputs_snapshot(self) -> bytes:
        """The values of the FMU's inputs now (a change means a jump of the held inputs at this point)."""
        inputs = _real_inputs(self.slave.description)
        if not inputs:
            return b""
        values = (ctypes.c_double * len(inputs))()
        self.calls.get_real(self.c, (ctypes.c_uint * len(inputs))(*inputs), len(inputs), values)
        return bytes(values)
