"""Fixed-step co-simulation master on FMPy's FMU API.

Every communication step k (t_k = t0 + k h with t0 the scenario's
``start_time``, computed from k, never accumulated) runs Gauss-Seidel along the
signal flow:

1. read the outputs that depend on the state only (a plant's ``y``, a
   reference's ``r``): they are the values at t_k left by the last step;
2. in signal-flow order, set each FMU's inputs from the values at t_k and read
   its direct-feedthrough outputs (a controller's ``v`` from ``r`` and ``y`` of
   the same communication point);
3. record the row of t_k;
4. ``fmi2DoStep(t_k, h)`` on every FMU.

The signal-flow order is a topological order of the feedthrough connections
(:func:`tcpa_fmi.orchestration.plan.signal_flow_order`); a cycle of feedthrough
connections is an algebraic loop and is rejected.  What a case does is its
plan (:func:`tcpa_fmi.orchestration.plan.make_plan`), the one the loop FMU runs too.

Each FMU is extracted and instantiated once per :class:`Master` and
``fmi2Reset`` between cases.  The hot loop calls the FMUs' C functions with
value-reference and value buffers allocated once per case
(:class:`tcpa_fmi.orchestration.native_loop.BoundPlan`), so a step does no allocation or
name lookup.  It runs, one event-free segment at a time, in one of two
implementations with bit-identical results:

- ``loop="native"`` (default): ``cosim_run`` of ``orchestration/core/cosim.c``,
  the co-simulation core, writing the rows into a preallocated NumPy array;
- ``loop="python"``: :func:`tcpa_fmi.orchestration.native_loop.python_segment`, the same
  loop in Python, kept as the reference.

Scenario events are applied between segments, in Python, by both.
"""

from __future__ import annotations

import ctypes
import functools
import itertools
import logging
import shutil
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2False,
    fmi2True,
)
from fmpy import calloc, free
from fmpy.fmi3 import (
    FMU3Model,
    FMU3Slave,
    fmi3Boolean,
    fmi3LogMessageCallback,
)
from fmpy.fmi1 import FMICallException
from fmpy.logging import addLoggerProxy

from tcpa_fmi.orchestration.errors import ScenarioError, SimulationError
from tcpa_fmi.orchestration.fmu_files import component_interfaces
from tcpa_fmi.orchestration.fmu_interface import (
    FmuInterface,
    choose_interface,
    claim_single_instance,
    instantiation_folder,
    release_single_instance,
)
from tcpa_fmi.orchestration.model_exchange import MeSlave, log_state_events, me_components, needs_python_loop
from tcpa_fmi.orchestration.names import check_name
from tcpa_fmi.orchestration.native_loop import BoundPlan, NativeSegments, load_library, python_segment
from tcpa_fmi.orchestration.native_loop.start import NativeStart
from tcpa_fmi.orchestration.overrides import check_overrides
from tcpa_fmi.orchestration.plan import LoopPlan, PlanEvent, Setting, make_plan, recorded_signals, signal_flow_order
from tcpa_fmi.orchestration.start_calls import StartCalls
from tcpa_fmi.orchestration.scenario import Case, Scenario, check_interfaces
from tcpa_fmi.orchestration.start_values import PRESET_FILE, Resolved, StartValues, interface_from_description, \
    with_options

logger = logging.getLogger(__name__)

_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]
_FMI3_CALLS = {"fmi2GetReal": "fmi3GetFloat64", "fmi2SetReal": "fmi3SetFloat64", "fmi2DoStep": "fmi3DoStep"}
_START_CALLS = {"fmi2SetupExperiment": "setupExperiment", "set start values": "set start values",
                "fmi2EnterInitializationMode": "enterInitializationMode",
                "fmi2ExitInitializationMode": "exitInitializationMode", "fmi2Reset": "reset"}
"""A call of ``cosim_start`` -> its name in the errors of :meth:`Master._initialise`."""
LOOPS = ("native", "python")
"""Implementations of the hot loop (``Master(loop=...)``, ``--loop``)."""


@dataclass
class _Instance:
    """One instantiated FMU with its interface tables."""

    name: str
    fmu: Any
    """FMPy's ``FMU2Slave`` or ``FMU3Slave``."""
    description: Any
    """FMPy's ModelDescription."""
    variables: dict[str, Any]
    unzipdir: str
    preset_table: str | None
    messages: list[str]
    interface: FmuInterface | None = None
    log: Any = None
    """The FMI 3.0 log callback (kept alive while the instance lives)."""

    @property
    def fmi_version(self) -> int:
        if isinstance(self.fmu, MeSlave):
            return self.fmu.fmi_version
        return 3 if isinstance(self.fmu, FMU3Slave) else 2

    @property
    def loop_version(self) -> int:
        """The version of the calls the loop makes: a model-exchange slave's are FMI 2.0-shaped (MeSlave)."""
        return 2 if isinstance(self.fmu, MeSlave) else self.fmi_version


class Master:
    """Co-simulate one scenario, case after case, with the FMUs of ``fmu_dir``.

    Parameters
    ----------
    scenario : Scenario
    fmu_dir : Path
        Folder holding ``<Name>.fmu`` for every FMU the scenario names.
    overrides : dict, optional
        ``"component.variable" -> value`` applied after presets, scenario and case
        values (the CLI's ``--set``), added to the scenario's own
        (:func:`tcpa_fmi.orchestration.start_values.with_options`).
    presets : dict, optional
        ``component -> preset`` replacing the scenario's preset of that component
        (the CLI's ``--preset``).
    loop : {"native", "python"}
        Implementation of the hot loop (the CLI's ``--loop``): the C loop of
        :mod:`tcpa_fmi.orchestration.native_loop`, built on first use, or the Python
        reference loop.  Both give bit-identical results.

    Raises
    ------
    MissingFmuError
        If an FMU file is missing.
    ScenarioError
        If the scenario names variables the FMUs do not have.
    NativeLoopBuildError
        If ``loop="native"`` and the C loop cannot be built.
    """

    def __init__(self, scenario: Scenario, fmu_dir: Path, overrides: dict[str, Any] | None = None,
                 presets: dict[str, str] | None = None, loop: str = "native"):
        if loop not in LOOPS:
            raise ValueError(f"loop = {loop!r}: must be one of {', '.join(LOOPS)}")
        self.loop = loop
        self._native = load_library() if loop == "native" else None
        self.scenario = scenario = with_options(scenario, presets, overrides)
        self.fmu_dir = Path(fmu_dir)
        self.interfaces = component_interfaces(scenario, self.fmu_dir)
        """Component name -> the interface of its FMU (:func:`component_interfaces`)."""
        self._me = me_components(scenario, self.interfaces, choose_interface)
        """Component name -> its solver, for the components run through model exchange."""
        if self._native is not None and needs_python_loop(scenario, self._me):
            self._native, self.loop = None, "python"
        check_overrides(scenario, {c.fmu: {v.name: (v.causality, v.type) for v in self.interfaces[n].variables.values()}
                                   for n, c in scenario.components.items()}, scenario.overrides)
        problems = check_interfaces(scenario, self.interfaces)
        if problems:
            raise ScenarioError(scenario.path, "interfaces", len(problems), "; ".join(problems))
        self._callbacks = self._make_callbacks()
        self._time: np.ndarray | None = None
        self._bound: tuple[Any, BoundPlan, Callable[..., Any]] | None = None
        self._starts: dict[str, StartCalls] = {}
        """Component name -> its last run's start values in their call arrays (:meth:`_starts_of`)."""
        self._start: NativeStart | None = None
        """The C start of the last run's instances (:meth:`_start_native`)."""
        self._instances: dict[str, _Instance] = {}
        self._fresh: set[str] = set()
        self._initialised: set[str] = set()
        self._failed: set[str] = set()
        """Instances that returned fmi2Error or fmi2Fatal: only fmi2Reset or fmi2FreeInstance may follow."""
        self._claimed: list[FmuInterface] = []
        try:
            for name in scenario.components:
                self._instances[name] = self._instantiate(name, self.interfaces[name])
        except BaseException:
            self.close()
            raise
        descriptions = self._descriptions()
        self.start = StartValues(scenario, {name: interface_from_description(i.description, i.preset_table)
                                            for name, i in self._instances.items()})
        """The resolver of the cases' start values and events."""
        self.columns = recorded_signals(scenario, descriptions)
        self.order = signal_flow_order(scenario, descriptions)

    # -- setup ------------------------------------------------------------------------

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        def log(env, instance_name, status, category, message):
            name = instance_name.decode() if instance_name else "?"
            text = message.decode(errors="replace") if message else ""
            level = logging.ERROR if status >= 3 else logging.WARNING if status >= 1 else logging.DEBUG
            logger.log(level, "[%s] %s", name, text)
            if name in self._instances and status >= 1:
                self._instances[name].messages.append(f"[{_STATUS[status]}] {text}")

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(callbacks))
        return callbacks

    def _instantiate(self, name: str, interface: FmuInterface) -> _Instance:
        """Unpack the component's FMU into a private folder of its own and instantiate its co-simulation
        interface (FMI 2.0 or 3.0); an FMU that can be instantiated only once per process is claimed first."""
        path, md = interface.path, interface.description
        me = self._me.get(name)
        identifier = (md.modelExchange if me is not None else md.coSimulation).modelIdentifier
        check_name(identifier, path, "modelIdentifier")  # names the binary loaded
        if interface.once_per_process:
            claim_single_instance(interface, f"{self.scenario.path}: components.{name}")
            self._claimed.append(interface)
        unzipdir = instantiation_folder(interface)
        if me is not None:
            slave = FMU3Model if interface.fmi_version == 3 else FMU2Model
        else:
            slave = FMU3Slave if interface.fmi_version == 3 else FMU2Slave
        fmu = slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=identifier, instanceName=name)
        instance = _Instance(name, fmu, md, {v.name: v for v in md.modelVariables}, unzipdir,
                             _preset_table(Path(unzipdir)) if interface.own else None, [], interface)
        self._instances[name] = instance
        if interface.fmi_version == 3:
            instance.log = fmi3LogMessageCallback(self._fmi3_logger(instance))
            self._call(instance, "instantiate", lambda: fmu.instantiate(loggingOn=True, logMessage=instance.log))
        else:
            self._call(instance, "instantiate", lambda: fmu.instantiate(callbacks=self._callbacks, loggingOn=True))
        if me is not None:  # stepped by the loop as a CS slave (model_exchange.MeSlave)
            instance.fmu = MeSlave(fmu, md, me, self.scenario.step_size, name, self._native,
                                   feedthrough=self.scenario.components[name].feedthrough is not False)
        self._fresh.add(name)
        return instance

    def _fmi3_logger(self, instance: _Instance) -> Callable[..., None]:
        """The FMI 3.0 log callback of one instance (FMI 3.0 passes no instance name: one callback each)."""
        def log(env, status, category, message):
            text = message.decode(errors="replace") if message else ""
            level = logging.ERROR if status >= 3 else logging.WARNING if status >= 1 else logging.DEBUG
            logger.log(level, "[%s] %s", instance.name, text)
            if status >= 1:
                instance.messages.append(f"[{_STATUS[status]}] {text}")

        return log

    def _renew(self, instance: _Instance) -> None:
        """Free ``instance`` and instantiate its FMU anew (where ``reset`` failed between runs)."""
        logger.info("%s: reset failed; freeing the instance and instantiating it anew", instance.name)
        self._free(instance)
        self._instances[instance.name] = self._instantiate(instance.name, instance.interface)

    def _free(self, instance: _Instance) -> None:
        try:
            instance.fmu.freeInstance()
        finally:
            shutil.rmtree(instance.unzipdir, ignore_errors=True)
            if instance.interface is not None and instance.interface in self._claimed:
                self._claimed.remove(instance.interface)
                release_single_instance(instance.interface)

    def _descriptions(self) -> dict[str, Any]:
        return {name: instance.description for name, instance in self._instances.items()}

    # -- running ----------------------------------------------------------------------

    def _call(self, instance: _Instance, what: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except Exception as exc:
            raise self._failure(instance, what, exc) from exc

    def _failure(self, instance: _Instance, what: str, exc: Exception) -> SimulationError:
        """The error of the call ``what`` on ``instance`` that raised ``exc``, with the FMU's last messages; an
        instance that returned fmi2Error or fmi2Fatal is marked failed."""
        if getattr(exc, "status", 0) >= 3:  # FMPy's FMICallException: fmi2Error or fmi2Fatal
            self._failed.add(instance.name)
        log = "; ".join(instance.messages[-5:]) or "no message logged"
        return SimulationError(f"{instance.name} ({what}) failed: {exc} FMU log: {log}")

    @property
    def native_library(self) -> ctypes.CDLL | None:
        """The C loop's library the master runs on, or None in the Python loop."""
        return self._native

    def start_values(self, case: Case) -> dict[str, dict[str, Any]]:
        """Values set before initialisation, per component: preset, scenario, case, overrides
        (:meth:`resolve`)."""
        return self.start.resolve(case).values

    def resolve(self, case: Case) -> Resolved:
        """The start values (with where each came from) and the events of ``case``
        (:meth:`tcpa_fmi.orchestration.start_values.StartValues.resolve`)."""
        return self.start.resolve(case)

    def plan(self, case: Case) -> LoopPlan:
        """The plan of ``case`` (:func:`tcpa_fmi.orchestration.plan.make_plan`) on these FMUs."""
        waiting = [name for name, instance in self._instances.items()
                   if isinstance(instance.fmu, MeSlave) and instance.fmu.feedthrough]
        return make_plan(self.scenario, case, self.start.resolve(case), self._descriptions(),
                         sampled_after_inputs=waiting)

    def run_case(self, case: Case, stop_time: float | None = None) -> np.ndarray:
        """Co-simulate one case from t0 = the scenario's ``start_time`` to ``stop_time`` (default: the scenario's).

        Returns FMPy's structured result array: ``time`` and one column per recorded signal.
        """
        time, columns = self.run_arrays(case, stop_time)
        dtype = [("time", np.float64)] + [(c, np.float64) for c in self.columns]
        result = np.empty(len(time), dtype=dtype)
        result["time"] = time
        for name, column in columns.items():
            result[name] = column
        return result

    def run_arrays(self, case: Case, stop_time: float | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """:meth:`run_case` without the structured array: the time [s] and each recorded signal, as arrays.

        The time array is shared by the runs of equal length (read-only); each signal is a column view of
        the run's own rows.
        """
        plan = self.plan(case)
        time, rows = self.run_plan(plan, stop_time)
        return time, {output.name: rows[:, i] for i, output in enumerate(plan.outputs)}

    def run_plan(self, plan: LoopPlan, stop_time: float | None = None,
                 rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Co-simulate ``plan`` (of :meth:`plan`, or one with other start values or fewer ``outputs``).

        Parameters
        ----------
        plan : LoopPlan
        stop_time : float, optional
            [s], default: the scenario's.
        rows : numpy.ndarray, optional
            C-contiguous float64 array of shape (steps + 1, len(plan.outputs)) to write the rows into
            (a caller running many plans reuses one); default: a new one.

        Returns
        -------
        time : numpy.ndarray
            [s], read-only, shared by the runs of equal length.
        rows : numpy.ndarray
            One row per communication point, one column per ``plan.outputs``.
        """
        s = self.scenario
        h, t0 = s.step_size, s.start_time
        stop_time = s.stop_time if stop_time is None else stop_time
        n_steps = int(round((stop_time - t0) / h))
        if self._native is not None and all(type(self._instances[e.name].fmu) is FMU2Slave
                                            and self._instances[e.name].fmu.fmiCallLogger is None
                                            for e in plan.components):
            self._start_native(plan, t0, stop_time)
        else:
            self._start_python(plan, t0, stop_time)

        bound, segment = self._segments(plan)
        if rows is None:
            rows = np.empty((n_steps + 1, bound.width), dtype=np.float64)
        events = {k: list(group) for k, group in itertools.groupby(plan.events, key=lambda e: e.k)}
        begin = 0
        for end in sorted(k for k in events if 0 <= k <= n_steps) + [n_steps + 1]:
            failure = segment(begin, end, n_steps, rows)
            log_state_events(instance.fmu for instance in self._instances.values())
            if failure is not None:
                name = plan.components[failure.component].name
                instance = self._instances[name]
                if failure.status >= 3:
                    self._failed.add(name)
                log = "; ".join(instance.messages[-5:]) or "no message logged"
                call = _FMI3_CALLS.get(failure.call, failure.call) if instance.loop_version == 3 else failure.call
                raise SimulationError(
                    f"case {plan.case}: {name} {call} failed at t = {t0 + failure.k * h:g} s with status "
                    f"{_STATUS[failure.status]}. FMU log: {log}")
            if end <= n_steps:
                self._apply_events(plan, events[end])
            begin = end
        if self._time is None or len(self._time) != n_steps + 1:
            self._time = t0 + np.arange(n_steps + 1) * h
            self._time.flags.writeable = False
        return self._time, rows

    def _start_python(self, plan: LoopPlan, t0: float, stop_time: float) -> None:
        """Reset (unless fresh) and initialise every component of ``plan``, one FMI call at a time."""
        for entry in plan.components:
            instance = self._instances[entry.name]
            instance.messages.clear()
            if entry.name not in self._fresh:
                self._reset_or_renew(instance)
                instance = self._instances[entry.name]
            fmu = instance.fmu
            self._failed.discard(entry.name)
            self._fresh.discard(entry.name)
            self._initialised.discard(entry.name)
            if isinstance(fmu, (FMU2Slave, FMU3Slave)):
                self._initialise(instance, self._starts_of(entry.name, fmu, entry.starts), t0, stop_time)
            elif instance.fmi_version == 3:
                self._call(instance, "set start values", lambda: _set(fmu, entry.starts))
                self._call(instance, "enterInitializationMode",
                           lambda: fmu.enterInitializationMode(startTime=t0, stopTime=stop_time))
            else:
                self._call(instance, "setupExperiment",
                           lambda: fmu.setupExperiment(startTime=t0, stopTime=stop_time))
                self._call(instance, "set start values", lambda: _set(fmu, entry.starts))
                self._call(instance, "enterInitializationMode", fmu.enterInitializationMode)
            if not isinstance(fmu, (FMU2Slave, FMU3Slave)):
                self._call(instance, "exitInitializationMode", fmu.exitInitializationMode)
            self._initialised.add(entry.name)

    def _start_native(self, plan: LoopPlan, t0: float, stop_time: float) -> None:
        """:meth:`_start_python` of FMI 2.0 co-simulation instances in one C call (``cosim_start``, the same calls
        in the same order; an instance whose reset fails is renewed, and the start goes on from it)."""
        names = [entry.name for entry in plan.components]
        for name in names:
            self._instances[name].messages.clear()
        first = 0
        while True:
            starts = [self._starts_of(e.name, self._instances[e.name].fmu, e.starts) for e in plan.components]
            if self._start is None or not self._start.fits(starts):
                self._start = NativeStart(self._native, starts)
            failure = self._start([name not in self._fresh for name in names], t0, stop_time, first)
            done = names[first:] if failure is None else names[first:failure.instance]
            self._fresh.difference_update(done)
            self._failed.difference_update(done)
            self._initialised.update(done)
            if failure is None:
                return
            instance = self._instances[names[failure.instance]]
            exc = FMICallException(function=failure.function, status=failure.status)
            if failure.call == "fmi2Reset" and instance.interface is not None:  # as _reset_or_renew
                logger.debug("%s", self._failure(instance, "reset", exc))
                self._failed.discard(instance.name)
                self._initialised.discard(instance.name)
                self._bound = None  # it holds the freed instance
                self._renew(instance)
                first = failure.instance
                continue
            if failure.call != "fmi2Reset":
                self._fresh.discard(instance.name)
                self._failed.discard(instance.name)
                self._initialised.discard(instance.name)
            raise self._failure(instance, _START_CALLS[failure.call], exc)

    def _starts_of(self, name: str, fmu: Any, starts: tuple[Setting, ...]) -> StartCalls:
        """The start values ``starts`` of component ``name`` in their call arrays: those of its last run with
        the values that differ refilled, or new ones where the variables, their order or the instance differ."""
        kept = self._starts.get(name)
        if kept is None or kept.fmu is not fmu or not kept.update(starts):
            kept = self._starts[name] = StartCalls(fmu, starts)
        return kept

    def _initialise(self, instance: _Instance, starts: StartCalls, t0: float, stop_time: float) -> None:
        """Initialise a co-simulation instance: the calls of FMPy's ``setupExperiment``, :func:`_set`,
        ``enterInitializationMode`` and ``exitInitializationMode`` (FMI 2.0; FMI 3.0 sets the start values first
        and passes the times to ``enterInitializationMode``), made on FMPy's FMI functions directly."""
        fmu = instance.fmu
        component = fmu.component
        call = starts.call
        what = "set start values"
        try:
            if starts.fmi3:
                starts.set()
                what = "enterInitializationMode"
                call("fmi3EnterInitializationMode", component, fmi3Boolean(False), 0.0, t0, fmi3Boolean(True),
                     stop_time)
                what = "exitInitializationMode"
                call("fmi3ExitInitializationMode", component)
            else:
                what = "setupExperiment"
                call("fmi2SetupExperiment", component, fmi2False, 0.0, t0, fmi2True, stop_time)
                what = "set start values"
                starts.set()
                what = "enterInitializationMode"
                call("fmi2EnterInitializationMode", component)
                what = "exitInitializationMode"
                call("fmi2ExitInitializationMode", component)
        except Exception as exc:
            raise self._failure(instance, what, exc) from exc

    def _segments(self, plan: LoopPlan) -> tuple[BoundPlan, Callable[..., Any]]:
        """The plan bound to the FMUs and its segment runner, kept for the next plan of the same layout
        (ports, recorded slots, time grid: what the loop reads of a plan; start values and events are not)."""
        layout = (tuple((e.name, e.state, e.inputs, e.feedthrough) for e in plan.components),
                  tuple(o.slot for o in plan.outputs), plan.n_slots, plan.start_time, plan.step_size)
        if self._bound is None or self._bound[0] != layout:
            bound = BoundPlan(plan, [self._instances[entry.name].fmu for entry in plan.components],
                              [self._instances[entry.name].loop_version for entry in plan.components])
            segment = (functools.partial(python_segment, bound) if self._native is None
                       else NativeSegments(self._native, bound))
            self._bound = (layout, bound, segment)
        return self._bound[1], self._bound[2]

    def reset(self) -> None:
        """``fmi2Reset`` every FMU now (also out of the error state a failed run left); the next run starts from it.

        Raises
        ------
        SimulationError
            If an FMU refuses the reset (after ``fmi2Fatal`` it is unusable).
        """
        for name in list(self._instances):
            if name not in self._fresh:
                self._reset_or_renew(self._instances[name])
                self._fresh.add(name)
            self._initialised.discard(name)
            self._failed.discard(name)

    def _reset_or_renew(self, instance: _Instance) -> None:
        """``reset`` the instance; where the FMU refuses after a run, free it and instantiate it anew."""
        try:
            self._call(instance, "reset", instance.fmu.reset)
        except SimulationError as exc:
            if instance.interface is None:
                raise
            logger.debug("%s", exc)
            self._failed.discard(instance.name)
            self._initialised.discard(instance.name)
            self._bound = None  # it holds the freed instance
            self._renew(instance)

    def _apply_events(self, plan: LoopPlan, events: list[PlanEvent]) -> None:
        """The values due at one point, a component's values together (:func:`_set`)."""
        for component, group in itertools.groupby(events, key=lambda e: e.component):
            instance = self._instances[plan.components[component].name]
            settings = [e.setting for e in group]
            self._call(instance, "event", lambda: _set(instance.fmu, settings))

    def close(self) -> None:
        """Terminate (if initialised and not failed) and free every FMU and remove the extracted folders.

        An FMU that returned fmi2Error or fmi2Fatal is only freed: the FMI 2.0 state machine allows no
        fmi2Terminate in the error state (FMI 2.0 section 2.1.5), nor before initialisation.
        """
        for name, instance in self._instances.items():
            if name in self._initialised and name not in self._failed:
                try:
                    instance.fmu.terminate()
                except Exception as exc:  # closing frees every instance, whatever one of them answers
                    logger.warning("%s: fmi2Terminate failed: %s", name, exc)
            try:
                self._free(instance)
            except Exception as exc:  # closing frees every instance, whatever one of them answers
                logger.warning("%s: freeInstance failed: %s", name, exc)
        for interface in self._claimed:
            release_single_instance(interface)
        self._claimed.clear()
        self._instances.clear()
        self._bound = None  # it holds the freed instances
        self._starts.clear()

    def __enter__(self) -> "Master":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _set(fmu: Any, settings: tuple[Setting, ...] | list[Setting]) -> None:
    """Set the values in their order, each run of consecutive values of one type with one call of its setter
    (``fmi2SetReal`` of an array sets its values in order: the same as one call per value); FMI 2.0 or 3.0."""
    if isinstance(fmu, FMU3Slave) or (isinstance(fmu, MeSlave) and fmu.fmi_version == 3):
        setters = {"R": fmu.setFloat64, "F": fmu.setFloat32, "I": fmu.setInt32, "B": fmu.setBoolean,
                   "S": fmu.setString}
    else:
        setters = {"R": fmu.setReal, "I": fmu.setInteger, "B": fmu.setBoolean, "S": fmu.setString}
    for type_, group in itertools.groupby(settings, key=lambda setting: setting.type):
        group = list(group)
        setters[type_]([setting.vr for setting in group], [setting.value for setting in group])


def _preset_table(unzipdir: Path) -> str | None:
    """The preset table an FMU built by tcpa-fmi reads (the one table of its parameters.toml)."""
    path = unzipdir.joinpath(*PRESET_FILE)
    if not path.is_file():
        return None
    with path.open("rb") as file:
        tables = [key for key, value in tomllib.load(file).items() if isinstance(value, dict)]
    return tables[0] if tables else None
