"""Fixed-step co-simulation master on FMPy's FMU API.

Every communication step k (t_k = t0 + k h, computed from k, never
accumulated) runs Gauss-Seidel along the signal flow:

1. read the outputs that depend on the state only (a plant's ``y``, a
   reference's ``r``): they are the values at t_k left by the last step;
2. in signal-flow order, set each FMU's inputs from the values at t_k and read
   its direct-feedthrough outputs (a controller's ``v`` from ``r`` and ``y`` of
   the same communication point);
3. record the row of t_k;
4. ``fmi2DoStep(t_k, h)`` on every FMU.

The signal-flow order is a topological order of the feedthrough connections
(A before B when B reads an output of A that depends directly on A's inputs);
a cycle of feedthrough connections is an algebraic loop and is rejected.

Each FMU is extracted and instantiated once per :class:`Master` and
``fmi2Reset`` between cases.  The hot loop calls the FMUs' C functions with
value-reference and value buffers allocated once per case, so a step does no
allocation or name lookup.  It runs in one of two implementations with
bit-identical results:

- ``loop="native"`` (default): :mod:`orchestration.native_loop`, a C loop
  called once per event-free segment with the FMUs' function pointers, which
  writes the rows into a preallocated NumPy array;
- ``loop="python"``: :meth:`_LoopPlan.run`, the same loop in Python, kept as
  the reference.

Scenario events are applied between segments, in Python, by both.
"""

from __future__ import annotations

import ctypes
import logging
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free
from fmpy.logging import addLoggerProxy

from orchestration.errors import MissingFmuError, ScenarioError, SimulationError
from orchestration.native_loop import SegmentRunner, load_library
from orchestration.scenario import Case, Scenario, check_interfaces

logger = logging.getLogger(__name__)

_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]
LOOPS = ("native", "python")
"""Implementations of the hot loop (``Master(loop=...)``, ``--loop``)."""
_PRESET_FILE = ("resources", "parameters.toml")


@dataclass
class _Instance:
    """One instantiated FMU with its interface tables."""

    name: str
    fmu: FMU2Slave
    variables: dict[str, Any]
    unzipdir: str
    preset_table: str | None
    messages: list[str]
    dependencies: dict[str, list]
    """Output name -> the variables it depends on directly (FMPy's ModelStructure reading)."""


def interfaces_of(fmu_dir: Path, names: set[str]) -> dict[str, dict[str, tuple[str, str]]]:
    """{FMU name -> {variable -> (causality, type)}} for the built FMUs among ``names``."""
    out = {}
    for name in names:
        path = fmu_dir / f"{name}.fmu"
        if path.is_file():
            md = read_model_description(str(path))
            out[name] = {v.name: (v.causality, v.type) for v in md.modelVariables}
    return out


class Master:
    """Co-simulate one scenario, case after case, with the FMUs of ``fmu_dir``.

    Parameters
    ----------
    scenario : Scenario
    fmu_dir : Path
        Folder holding ``<Name>.fmu`` for every FMU the scenario names.
    overrides : dict, optional
        ``"component.variable" -> value`` applied after presets, scenario and case
        values (the CLI's ``--set``).
    presets : dict, optional
        ``component -> preset`` replacing the scenario's preset of that component
        (the CLI's ``--preset``).
    loop : {"native", "python"}
        Implementation of the hot loop (the CLI's ``--loop``): the C loop of
        :mod:`orchestration.native_loop`, built on first use, or the Python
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
        self.scenario = scenario
        self.fmu_dir = Path(fmu_dir)
        self.overrides = dict(overrides or {})
        self.presets = {name: c.preset for name, c in scenario.components.items()}
        self.presets.update(presets or {})
        fmus = {c.fmu for c in scenario.components.values()}
        missing = [f"components.{name}.fmu = {c.fmu!r}" for name, c in scenario.components.items()
                   if not (self.fmu_dir / f"{c.fmu}.fmu").is_file()]
        if missing:
            built = sorted(p.stem for p in self.fmu_dir.glob("*.fmu"))
            raise MissingFmuError(
                f"{scenario.path}: {'; '.join(missing)}: no such FMU in {self.fmu_dir} "
                f"(built: {', '.join(built) or 'none'}; run `tcpa-fmi build`)")
        interfaces = interfaces_of(self.fmu_dir, fmus)
        problems = check_interfaces(scenario, interfaces)
        for key in self.overrides:
            component, _, variable = key.partition(".")
            if component not in scenario.components:
                problems.append(f"--set {key}: unknown component {component!r}")
            elif variable not in interfaces[scenario.components[component].fmu]:
                problems.append(f"--set {key}: FMU {scenario.components[component].fmu} has no variable {variable!r}")
        if problems:
            raise ScenarioError(scenario.path, "interfaces", len(problems), "; ".join(problems))
        self._callbacks = self._make_callbacks()
        self._instances: dict[str, _Instance] = {}
        self._fresh: set[str] = set()
        self._initialised: set[str] = set()
        for name, component in scenario.components.items():
            self._instances[name] = self._instantiate(name, component.fmu)
        self.columns = self._recorded_signals()
        self.order = self._signal_flow_order()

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

    def _instantiate(self, name: str, fmu_name: str) -> _Instance:
        path = self.fmu_dir / f"{fmu_name}.fmu"
        md = read_model_description(str(path))
        unzipdir = extract(str(path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        instance = _Instance(name, fmu, {v.name: v for v in md.modelVariables}, unzipdir,
                             _preset_table(Path(unzipdir)), [],
                             {u.variable.name: u.dependencies for u in md.outputs})
        self._instances[name] = instance
        self._call(instance, "instantiate", lambda: fmu.instantiate(callbacks=self._callbacks, loggingOn=True))
        self._fresh.add(name)
        return instance

    def _recorded_signals(self) -> list[str]:
        s = self.scenario
        signals = [src for src, _ in s.connections] + list(s.record)
        signals += [sig for m in s.metrics for sig in (m.output, m.reference)]
        signals += [sig for f in s.figures for p in f.panels for sig in p.signals]
        unique = []
        for sig in signals:
            component, variable = sig.split(".")
            if self._instances[component].variables[variable].type == "Real" and sig not in unique:
                unique.append(sig)
        return unique

    def _depends_on_inputs(self, signal: str) -> bool:
        component, variable = signal.split(".")
        md_var = self._instances[component].variables[variable]
        deps = self._instances[component].dependencies.get(variable)
        return md_var.causality != "output" or deps is None or len(deps) > 0

    def _signal_flow_order(self) -> list[str]:
        names = list(self._instances)
        before = {n: set() for n in names}
        for source, target in self.scenario.connections:
            src, dst = source.split(".")[0], target.split(".")[0]
            if src != dst and self._depends_on_inputs(source):
                before[dst].add(src)
        order, done = [], set()
        while len(order) < len(names):
            ready = [n for n in names if n not in done and before[n] <= done]
            if not ready:
                loop = [n for n in names if n not in done]
                raise ScenarioError(self.scenario.path, "connections", loop,
                                    "algebraic loop: these components feed each other through direct feedthrough")
            order.extend(ready)
            done.update(ready)
        return order

    # -- running ----------------------------------------------------------------------

    def _call(self, instance: _Instance, what: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except Exception as exc:
            log = "; ".join(instance.messages[-5:]) or "no message logged"
            raise SimulationError(f"{instance.name} ({what}) failed: {exc} FMU log: {log}") from exc

    def _set_values(self, instance: _Instance, values: dict[str, Any]) -> None:
        fmu = instance.fmu
        for variable, value in values.items():
            var = instance.variables[variable]
            vr = [var.valueReference]
            if var.type == "Real":
                fmu.setReal(vr, [float(value)])
            elif var.type == "Integer":
                fmu.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                fmu.setBoolean(vr, [bool(value)])
            else:
                fmu.setString(vr, [str(value)])

    def start_values(self, case: Case) -> dict[str, dict[str, Any]]:
        """Values set before initialisation, per component: preset, scenario, case, overrides."""
        from tcpa_fmi.presets import load_preset

        values: dict[str, dict[str, Any]] = {}
        for name, component in self.scenario.components.items():
            instance = self._instances[name]
            chosen: dict[str, Any] = {}
            preset = self.presets.get(name)
            if preset is not None and instance.preset_table is not None:
                table = load_preset(preset, instance.preset_table)
                chosen.update({k: v for k, v in table.items()
                               if k in instance.variables and instance.variables[k].causality == "parameter"})
            chosen.update(component.parameters)
            values[name] = chosen
        for key, value in list(case.settings.items()) + list(self.overrides.items()):
            component, variable = key.split(".")
            values[component][variable] = value
        return values

    def run_case(self, case: Case, stop_time: float | None = None) -> np.ndarray:
        """Co-simulate one case from t = 0 to ``stop_time`` (default: the scenario's).

        Returns FMPy's structured result array: ``time`` and one column per recorded signal.
        """
        s = self.scenario
        h = s.step_size
        stop_time = s.stop_time if stop_time is None else stop_time
        n_steps = int(round(stop_time / h))
        start = self.start_values(case)
        for name in self.order:
            instance = self._instances[name]
            instance.messages.clear()
            fmu = instance.fmu
            if name not in self._fresh:
                self._call(instance, "reset", fmu.reset)
            self._fresh.discard(name)
            self._initialised.discard(name)
            self._call(instance, "setupExperiment", lambda: fmu.setupExperiment(startTime=0.0, stopTime=stop_time))
            self._call(instance, "set start values", lambda: self._set_values(instance, start[name]))
            self._call(instance, "enterInitializationMode", fmu.enterInitializationMode)
            self._call(instance, "exitInitializationMode", fmu.exitInitializationMode)
            self._initialised.add(name)

        plan = _LoopPlan(self, case)
        try:
            data = plan.run(n_steps, h) if self._native is None else plan.run_native(self._native, n_steps, h)
        except _StepFailure as failure:
            instance = self._instances[failure.component]
            log = "; ".join(instance.messages[-5:]) or "no message logged"
            raise SimulationError(f"case {case.name}: {failure.component} {failure.what} failed at t = "
                                  f"{failure.time:g} s with status {_STATUS[failure.status]}. FMU log: {log}") from None
        dtype = [("time", np.float64)] + [(c, np.float64) for c in self.columns]
        result = np.empty(n_steps + 1, dtype=dtype)
        result["time"] = np.arange(n_steps + 1) * h
        for i, column in enumerate(plan.column_order):
            result[column] = data[:, i]
        return result

    def close(self) -> None:
        """Terminate (if initialised) and free every FMU and remove the extracted folders."""
        for name, instance in self._instances.items():
            if name in self._initialised:  # fmi2Terminate is not allowed before initialisation
                try:
                    instance.fmu.terminate()
                except Exception:  # an FMU that failed may refuse to terminate
                    pass
            instance.fmu.freeInstance()
            shutil.rmtree(instance.unzipdir, ignore_errors=True)
        self._instances.clear()

    def __enter__(self) -> "Master":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _StepFailure(Exception):
    def __init__(self, component: str, what: str, time: float, status: int):
        self.component, self.what, self.time, self.status = component, what, time, status


class _LoopPlan:
    """Buffers and copy lists of the hot loop, built once per case."""

    def __init__(self, master: Master, case: Case):
        scenario = master.scenario
        self.master = master
        recorded = set(master.columns)
        inputs_of: dict[str, list[tuple[str, str]]] = {n: [] for n in master.order}
        for source, target in scenario.connections:
            inputs_of[target.split(".")[0]].append((source, target.split(".")[1]))
        # every output a component must deliver: connected sources and recorded signals
        needed: dict[str, list[str]] = {n: [] for n in master.order}
        for signal in [src for src, _ in scenario.connections] + master.columns:
            component, variable = signal.split(".")
            if variable not in needed[component]:
                needed[component].append(variable)

        self.components = []
        self.slots: dict[str, tuple[Any, int]] = {}
        for name in master.order:
            instance = master._instances[name]
            state_vars = [v for v in needed[name] if not master._depends_on_inputs(f"{name}.{v}")]
            ft_vars = [v for v in needed[name] if v not in state_vars]
            entry = {
                "name": name,
                "dll": instance.fmu.dll,
                "c": instance.fmu.component,
                "state": _buffers(instance, state_vars),
                "ft": _buffers(instance, ft_vars),
                "inputs": _buffers(instance, [target for _, target in inputs_of[name]]),
                "sources": [src for src, _ in inputs_of[name]],
            }
            for i, v in enumerate(state_vars):
                self.slots[f"{name}.{v}"] = (entry["state"][2], i)
            for i, v in enumerate(ft_vars):
                self.slots[f"{name}.{v}"] = (entry["ft"][2], i)
            self.components.append(entry)
        for entry in self.components:
            entry["copies"] = [(i,) + self.slots[src] for i, src in enumerate(entry["sources"])]
        self.column_order = [sig for sig in self.slots if sig in recorded]
        self.record = [self.slots[sig] for sig in self.column_order]
        # communication point -> values set there (events sorted by time; two in one step are merged)
        self.events: dict[int, dict[str, Any]] = {}
        for event in scenario.events:
            k = int(np.ceil(event.time / scenario.step_size - 1e-9))
            self.events.setdefault(k, {}).update(event.values)

    def _apply_event(self, values: dict[str, Any]) -> None:
        per_component: dict[str, dict[str, Any]] = {}
        for key, value in values.items():
            component, variable = key.split(".")
            per_component.setdefault(component, {})[variable] = value
        for component, vals in per_component.items():
            instance = self.master._instances[component]
            self.master._call(instance, "event", lambda: self.master._set_values(instance, vals))

    def run(self, n_steps: int, h: float) -> np.ndarray:
        comps = self.components
        state_reads = [(e["dll"].fmi2GetReal, e["c"], e["state"], e["name"]) for e in comps if e["state"][0]]
        flow = [(e["dll"].fmi2SetReal, e["dll"].fmi2GetReal, e["c"], e["inputs"], e["ft"], e["copies"], e["name"])
                for e in comps]
        steps = [(e["dll"].fmi2DoStep, e["c"], e["name"]) for e in comps]
        record = self.record
        width = len(record)
        flat: list[float] = []
        append = flat.append
        events = self.events
        for k in range(n_steps + 1):
            t = k * h
            if k in events:
                self._apply_event(events[k])
            for get_real, c, (n, vrs, vals), name in state_reads:
                status = get_real(c, vrs, n, vals)
                if status > 1:
                    raise _StepFailure(name, "fmi2GetReal", t, status)
            for set_real, get_real, c, (n_in, in_vrs, in_vals), (n_ft, ft_vrs, ft_vals), copies, name in flow:
                if n_in:
                    for i, buf, j in copies:
                        in_vals[i] = buf[j]
                    status = set_real(c, in_vrs, n_in, in_vals)
                    if status > 1:
                        raise _StepFailure(name, "fmi2SetReal", t, status)
                if n_ft:
                    status = get_real(c, ft_vrs, n_ft, ft_vals)
                    if status > 1:
                        raise _StepFailure(name, "fmi2GetReal", t, status)
            for buf, j in record:
                append(buf[j])
            if k == n_steps:
                break
            for do_step, c, name in steps:
                status = do_step(c, t, h, 1)
                if status > 1:
                    raise _StepFailure(name, "fmi2DoStep", t, status)
        return np.array(flat).reshape(n_steps + 1, width)

    def run_native(self, library, n_steps: int, h: float) -> np.ndarray:
        """:meth:`run` with the segments between events in C (:mod:`orchestration.native_loop`)."""
        runner = SegmentRunner(library, self.components, self.record)
        rows = np.empty((n_steps + 1, len(self.record)), dtype=np.float64)
        events = self.events
        boundaries = sorted(k for k in events if 0 <= k <= n_steps)
        begin = 0
        for end in boundaries + [n_steps + 1]:
            failure = runner.run(begin, end, n_steps, h, rows)
            if failure is not None:
                name = self.components[failure.component]["name"]
                raise _StepFailure(name, failure.call, failure.k * h, failure.status)
            if end <= n_steps:
                self._apply_event(events[end])
            begin = end
        return rows


def _buffers(instance: _Instance, variables: list[str]):
    n = len(variables)
    vrs = (ctypes.c_uint * n)(*[instance.variables[v].valueReference for v in variables])
    vals = (ctypes.c_double * n)()
    return n, vrs, vals


def _preset_table(unzipdir: Path) -> str | None:
    """The preset table an FMU built by tcpa-fmi reads (the header of its parameters.toml)."""
    path = unzipdir.joinpath(*_PRESET_FILE)
    if not path.is_file():
        return None
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.strip()
        if line.startswith("[") and line.endswith("]"):
            return line[1:-1]
    return None
