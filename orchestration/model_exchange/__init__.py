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

from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.model_exchange.calls import (MAX_LOGGED_EVENTS, MeCvode, MeState, _address, _declare,
                                                         _Fmi2MeCalls, _Fmi3MeCalls, _FMI2_FUNCTIONS,
                                                         _FMI3_FUNCTIONS, _has_feedthrough, _MeFmi3,
                                                         _real_inputs, _STEPPER_FIELDS, load_sundials)
from tcpa_fmi.orchestration.model_exchange.python_stepper import PythonStepper

logger = logging.getLogger(__name__)

METHODS = ("rk4", "euler", "cvode")
DEFAULT_METHOD = "rk4"
DEFAULT_STEP_DIVISOR = 10
"""Default solver step: the communication step divided by this."""
DEFAULT_RTOL = 1e-8
"""Default relative tolerance of CVODE (FMPy's ``simulate_fmu`` default is 1e-4)."""

_METHOD_CODES = {"euler": 0, "rk4": 1, "cvode": 2}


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
