"""The co-simulation plan: one case of a scenario as the calls of one communication step, as data.

:func:`make_plan` is built once per case and serves both the master
(:class:`tcpa_fmi.orchestration.master.Master`, whose C loop ``orchestration/core/cosim.c``
and Python reference loop both run it) and the loop FMU (``tcpa-fmi export-fmu``,
which compiles it into its library as the C data of ``loop_plan.c`` for the same C):

- the components in signal-flow order (:func:`signal_flow_order`), each with
  the start values the master sets (preset, scenario, case, overrides, in that
  order, one call per value), the outputs it reads before the flow (state
  only: no direct dependency on an input), the inputs it sets and the
  feedthrough outputs it reads after them;
- the *slots*, the doubles the values move through: the state outputs of every
  component, then the feedthrough outputs of every component (each component's
  contiguous, in component order: the order the point reads them), then one per
  loop input;
- the recorded signals (:func:`recorded_signals`, the columns of the CSV
  ``tcpa-fmi run`` writes; the loop FMU's outputs) and the loop FMU's inputs;
- the scenario's events as (communication point k, component, value), grouped
  and ordered as the master applies them; time is ``start_time + k h``.  A
  relative event value (``{ scale = f }``, :attr:`tcpa_fmi.orchestration.scenario.Event.scales`)
  is f times the case's own start value of the variable (the resolver's
  :class:`~tcpa_fmi.orchestration.start_values.Resolved` events: the preset, the
  scenario, the case's settings, a sweep sample's drawn value, ``--set``), so a
  sweep that draws a0 scales each drawn a0, not the nominal one.

``--input component.variable`` (``inputs``, loop FMU only) makes a component
input an input of the loop FMU: its connection, if any, is removed.
Components that only produced what the inputs now bring in are left out, with
their connections, recorded signals and events:

1. a component whose connections out all end at replaced inputs
   (``--input controller.r`` drops the Reference of a closed loop,
   ``--input plant.v`` the controller);
2. then, repeatedly, a component whose connections out all end at replaced
   inputs or left-out components, unless it is downstream of an input (fed,
   through the remaining connections, by a component that takes an input):
   with ``--input plant.v`` the Reference goes too, leaving the plant alone,
   while with ``--input actuator1.v --input actuator2.v`` the arm, whose only
   connection out fed the dropped controller, stays, driven by the actuators.

A component without any connection out (a sink) is kept.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Collection, Sequence

from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.scenario import Case, Event, Scenario
from tcpa_fmi.orchestration.start_values import Resolved

logger = logging.getLogger(__name__)

TYPE_CODES = {"Real": "R", "Float64": "R", "Integer": "I", "Int32": "I", "Enumeration": "I", "Boolean": "B",
              "String": "S", "Float32": "F"}
"""Code (in :class:`Setting` and the loop FMU's ``loop_plan.c``) of each FMI 2.0 / FMI 3.0 variable type the
components use."""


class ExportOptionError(ScenarioError):
    """A command-line option of ``export-fmu`` (``--case``, ``--input``) names something the scenario lacks.

    The message names the scenario file, the option and its value.
    """


@dataclass(frozen=True)
class Setting:
    """A value set on a component variable (start value or event)."""

    variable: str
    type: str
    """Type code: R, I, B, S or F (Float32, FMI 3.0) (:data:`TYPE_CODES`)."""
    vr: int
    value: Any


@dataclass(frozen=True)
class Port:
    """A component variable and the slot its value comes from (input) or goes to (output)."""

    variable: str
    vr: int
    slot: int


@dataclass(frozen=True)
class PlanComponent:
    """One component of the loop, with the calls the master makes on it."""

    name: str
    fmu: str
    starts: tuple[Setting, ...]
    state: tuple[Port, ...]
    inputs: tuple[Port, ...]
    feedthrough: tuple[Port, ...]


@dataclass(frozen=True)
class LoopVariable:
    """A recorded signal (an output of the loop FMU) or an input of the loop FMU, named ``component.variable``."""

    name: str
    slot: int
    unit: str | None
    description: str
    start: float | None = None
    """Inputs: the component input's start value."""
    depends_on: tuple[str, ...] = ()
    """Outputs: the loop inputs it depends on directly (through feedthrough)."""


@dataclass(frozen=True)
class PlanEvent:
    """A value set on component ``component`` (an index into the plan's components) at point ``k``."""

    k: int
    component: int
    setting: Setting


@dataclass(frozen=True)
class LoopPlan:
    """Everything the master or the loop FMU needs to run one case (see the module docstring)."""

    scenario: str
    case: str
    start_time: float
    """t0 [s]: communication point k is at t0 + k step_size."""
    step_size: float
    stop_time: float
    components: tuple[PlanComponent, ...]
    n_slots: int
    outputs: tuple[LoopVariable, ...]
    """The recorded signals, in the order of the result's columns (the loop FMU's outputs)."""
    inputs: tuple[LoopVariable, ...]
    events: tuple[PlanEvent, ...]
    dropped: tuple[str, ...]
    """Components left out (see the module docstring)."""
    dropped_events: tuple[tuple[float, str], ...]
    """(time [s], component.variable) of event values on dropped components."""


def _split(signal: str) -> tuple[str, str]:
    component, variable = signal.split(".")
    return component, variable


def check_inputs(scenario: Scenario, variables: dict[str, dict[str, Any]], inputs: Sequence[str]) -> list[str]:
    """The ``--input`` values, checked: ``component.variable`` naming a component input, each once.

    Raises
    ------
    ExportOptionError
        Naming the option and the value.
    """
    checked: list[str] = []
    for signal in inputs:
        def fail(reason: str) -> ExportOptionError:
            return ExportOptionError(scenario.path, "--input", signal, reason)

        if not isinstance(signal, str) or signal.count(".") != 1 or "" in signal.split("."):
            raise fail("must be COMPONENT.VARIABLE")
        component, variable = _split(signal)
        if component not in scenario.components:
            raise fail(f"unknown component {component!r} (have: {', '.join(scenario.components)})")
        table = variables[component]
        if variable not in table:
            raise fail(f"FMU {scenario.components[component].fmu} has no variable {variable!r} "
                       f"(inputs: {', '.join(v for v, var in table.items() if var.causality == 'input')})")
        if table[variable].causality != "input":
            raise fail(f"{variable} is not an input of {component} (its causality is {table[variable].causality})")
        if signal in checked:
            raise fail("given twice")
        checked.append(signal)
    return checked


def dropped_components(scenario: Scenario, inputs: Sequence[str]) -> list[str]:
    """Components left out when ``inputs`` become loop inputs (see the module docstring)."""
    outgoing: dict[str, list[str]] = {name: [] for name in scenario.components}
    for source, target in scenario.connections:
        outgoing[_split(source)[0]].append(target)
    edges = [(_split(s)[0], _split(t)[0]) for s, t in scenario.connections if t not in inputs]
    downstream = {_split(signal)[0] for signal in inputs}
    grown = True
    while grown:
        new = {b for a, b in edges if a in downstream and b not in downstream}
        downstream |= new
        grown = bool(new)
    dropped = [name for name, targets in outgoing.items() if targets and all(t in inputs for t in targets)]
    grown = True
    while grown:
        new = [name for name, targets in outgoing.items()
               if name not in dropped and name not in downstream and targets
               and all(t in inputs or _split(t)[0] in dropped for t in targets)]
        dropped += new
        grown = bool(new)
    return [name for name in scenario.components if name in dropped]


def _depends_on_inputs(var: Any, dependencies: dict[str, Any]) -> bool:
    """An output with no direct input dependency is read before the flow; anything else after its inputs."""
    deps = dependencies.get(var.name)
    return var.causality != "output" or deps is None or any(d.causality == "input" for d in deps)


def _tables(scenario: Scenario, descriptions: dict[str, Any]) -> tuple[dict[str, dict[str, Any]],
                                                                       dict[str, dict[str, Any]]]:
    """Component -> {variable name -> FMPy variable}, component -> {output name -> its dependencies}.

    An output that declares no dependencies depends on every input (the standard's default); a component
    with ``feedthrough = false`` has outputs that depend on no input (the user asserts it)."""
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in descriptions.items()}
    dependencies = {name: {u.variable.name: u.dependencies for u in md.outputs} for name, md in descriptions.items()}
    for name, component in scenario.components.items():
        if component.feedthrough is False and name in dependencies:
            dependencies[name] = {output: [] for output in dependencies[name]}
    return variables, dependencies


def signal_flow_order(scenario: Scenario, descriptions: dict[str, Any]) -> list[str]:
    """The components in a topological order of the feedthrough connections.

    A comes before B when B reads an output of A that depends directly on A's inputs.

    Raises
    ------
    ScenarioError
        If feedthrough connections form a cycle (an algebraic loop).
    """
    variables, dependencies = _tables(scenario, descriptions)
    names = list(scenario.components)
    before: dict[str, set[str]] = {n: set() for n in names}
    for source, target in scenario.connections:
        (src, variable), dst = _split(source), _split(target)[0]
        if src != dst and _depends_on_inputs(variables[src][variable], dependencies[src]):
            before[dst].add(src)
    order: list[str] = []
    while len(order) < len(names):
        ready = [n for n in names if n not in order and before[n] <= set(order)]
        if not ready:
            left = [n for n in names if n not in order]
            raise ScenarioError(scenario.path, "connections", left, _loop_message(scenario, left, variables,
                                                                                   dependencies))
        order.extend(ready)
    return order


def _loop_message(scenario: Scenario, left: list[str], variables, dependencies) -> str:
    """The algebraic loop among the components ``left``: its feedthrough connections and the way out."""
    links, undeclared = [], []
    for i, (source, target) in enumerate(scenario.connections):
        (src, variable), dst = _split(source), _split(target)[0]
        if src in left and dst in left and src != dst and _depends_on_inputs(variables[src][variable],
                                                                              dependencies[src]):
            links.append(f"connections[{i}] {source} -> {target}")
            if dependencies[src].get(variable) is None and src not in undeclared:
                undeclared.append(src)
    text = f"algebraic loop: {', '.join(left)} feed each other through direct feedthrough ({'; '.join(links)})"
    if undeclared:
        text += (f"; {', '.join(undeclared)} declare(s) no output dependencies, so each output counts as depending "
                 f"on every input: declare the outputs' dependencies in the FMU's modelDescription.xml, or set "
                 f"feedthrough = false on the component if its outputs depend on no input")
    return text


def recorded_signals(scenario: Scenario, descriptions: dict[str, Any]) -> list[str]:
    """The Real signals a run records, each once: connected sources, ``record``, metrics, figure panels."""
    variables, _ = _tables(scenario, descriptions)
    signals = [src for src, _ in scenario.connections] + list(scenario.record)
    signals += [sig for m in scenario.metrics for sig in (m.output, m.reference)]
    signals += [sig for f in scenario.figures for p in f.panels for sig in p.signals]
    unique: list[str] = []
    for sig in signals:
        component, variable = _split(sig)
        if TYPE_CODES.get(variables[component][variable].type) == "R" and sig not in unique:
            unique.append(sig)
    return unique


def make_plan(scenario: Scenario, case: Case, resolved: Resolved,
              descriptions: dict[str, Any], inputs: Sequence[str] = (),
              sampled_after_inputs: Collection[str] = ()) -> LoopPlan:
    """The plan of one case.

    Parameters
    ----------
    scenario : Scenario
    case : Case
    resolved : Resolved
        The case's start values and events
        (:meth:`tcpa_fmi.orchestration.start_values.StartValues.resolve`).
    descriptions : dict
        Component -> FMPy ``ModelDescription`` of its FMU.
    inputs : sequence of str
        ``component.variable`` inputs of components that become inputs of the loop FMU.
    sampled_after_inputs : collection of str
        The components whose event at a communication point t_k waits for their inputs of t_k (model
        exchange with a feedthrough output: ``orchestration/core/me_step.h``).  Their outputs that depend on
        no input and feed no connection (recorded only) are read after their inputs, as their feedthrough
        outputs are: read before, they would still hold the sample of t_k - h.

    Raises
    ------
    ExportOptionError
        If an input is malformed or belongs to a component that is left out.
    ScenarioError
        If an event sets a variable that an input replaces.
    """
    variables, dependencies = _tables(scenario, descriptions)
    order, columns = signal_flow_order(scenario, descriptions), recorded_signals(scenario, descriptions)
    inputs = check_inputs(scenario, variables, inputs)
    dropped = dropped_components(scenario, inputs)
    for signal in inputs:
        owner = _split(signal)[0]
        if owner in dropped:
            raise ExportOptionError(scenario.path, "--input", signal,
                                    f"component {owner} would be left out: its outputs only feed "
                                    f"--input {', '.join(i for i in inputs if i != signal)}")
    for i, event in enumerate(scenario.events):
        for key in event.targets:
            if key in inputs:
                raise ScenarioError(scenario.path, f"events[{i}].set", key,
                                    f"scenario {scenario.id}: the event at t = {event.time:g} s sets {key}, which "
                                    f"--input makes an input of the loop FMU; the loop FMU could not carry it")
    kept = [name for name in order if name not in dropped]
    connections = [(s, t) for s, t in scenario.connections
                   if t not in inputs and _split(s)[0] not in dropped and _split(t)[0] not in dropped]
    recorded = [sig for sig in columns if _split(sig)[0] not in dropped]

    # every output a component must deliver, in the master's order: connected sources, then recorded signals
    needed: dict[str, list[str]] = {name: [] for name in kept}
    for signal in [s for s, _ in connections] + recorded:
        component, variable = _split(signal)
        if variable not in needed[component]:
            needed[component].append(variable)
    slot: dict[str, int] = {}
    split: dict[str, tuple[list[str], list[str]]] = {}
    for name in kept:
        state = [v for v in needed[name] if not _depends_on_inputs(variables[name][v], dependencies[name])]
        if name in sampled_after_inputs:
            sources = {_split(s)[1] for s, _ in connections if _split(s)[0] == name}
            state = [v for v in state if v in sources]
        feedthrough = [v for v in needed[name] if v not in state]
        split[name] = (state, feedthrough)
    # in the order the point reads them: the state outputs of all the components, then their feedthrough outputs
    # (a controller's inputs from the state reads, e.g. r and y, are then consecutive slots, handed over as they are)
    for part in (0, 1):
        for name in kept:
            for v in split[name][part]:
                slot[f"{name}.{v}"] = len(slot)
    input_slot = {signal: len(slot) + i for i, signal in enumerate(inputs)}

    components = []
    for name in kept:
        table = variables[name]
        state, feedthrough = split[name]
        ports = []
        for source, target in scenario.connections:
            if _split(target)[0] != name:
                continue
            if target in inputs:
                ports.append(Port(_split(target)[1], table[_split(target)[1]].valueReference, input_slot[target]))
            elif (source, target) in connections:
                ports.append(Port(_split(target)[1], table[_split(target)[1]].valueReference, slot[source]))
        for signal in inputs:
            variable = _split(signal)[1]
            if _split(signal)[0] == name and all(p.variable != variable for p in ports):
                ports.append(Port(variable, table[variable].valueReference, input_slot[signal]))
        starts = tuple(_setting(table[variable], value) for variable, value in resolved.values[name].items())
        components.append(PlanComponent(
            name=name, fmu=scenario.components[name].fmu, starts=starts,
            state=tuple(Port(v, table[v].valueReference, slot[f"{name}.{v}"]) for v in state),
            inputs=tuple(ports),
            feedthrough=tuple(Port(v, table[v].valueReference, slot[f"{name}.{v}"]) for v in feedthrough)))

    depends = _input_dependencies(connections, inputs, variables, dependencies)
    outputs = tuple(
        LoopVariable(signal, slot[signal], variables[_split(signal)[0]][_split(signal)[1]].unit,
                     _describe(scenario, signal, variables), depends_on=depends(signal))
        for signal in recorded)
    loop_inputs = tuple(
        LoopVariable(signal, input_slot[signal], variables[_split(signal)[0]][_split(signal)[1]].unit,
                     _describe(scenario, signal, variables),
                     start=float(variables[_split(signal)[0]][_split(signal)[1]].start or 0.0))
        for signal in inputs)
    events, dropped_events = _events(scenario, resolved.events, kept, variables)
    if dropped:
        logger.info("%s: left out %s (outputs only feed --input %s)", scenario.id, ", ".join(dropped),
                    ", ".join(inputs))
    return LoopPlan(scenario.id, case.name, scenario.start_time, scenario.step_size, scenario.stop_time,
                    tuple(components),
                    len(slot) + len(inputs), outputs, loop_inputs, events, tuple(dropped), dropped_events)


def _setting(var: Any, value: Any) -> Setting:
    """A start or event value, converted to the type the setter takes (float, int, bool, str)."""
    code = TYPE_CODES.get(var.type)
    if code is None:
        raise ValueError(f"variable {var.name} has type {var.type}, which the loop FMU cannot set")
    convert = {"R": float, "I": int, "B": bool, "S": str, "F": float}[code]
    return Setting(var.name, code, var.valueReference, convert(value))


def _describe(scenario: Scenario, signal: str, variables: dict[str, dict[str, Any]]) -> str:
    component, variable = _split(signal)
    text = variables[component][variable].description or variable
    return f"{component} ({scenario.components[component].fmu}): {text}"


def event_point(scenario: Scenario, time: float) -> int:
    """The communication point k at which a value set at ``time`` [s] takes effect: the first with t_k >= time."""
    return math.ceil((time - scenario.start_time) / scenario.step_size - 1e-9)


def _events(scenario: Scenario, resolved: tuple[Event, ...], kept: list[str], variables: dict[str, dict[str, Any]]):
    """Events (``resolved``: absolute values) as the master applies them: per point k (:func:`event_point`),
    values of one point merged (a later event wins), then per component in order of first appearance, one
    call per value."""
    merged: dict[int, dict[str, Any]] = {}
    times: dict[int, float] = {}
    for event in resolved:
        k = event_point(scenario, event.time)
        merged.setdefault(k, {}).update(event.values)
        times.setdefault(k, event.time)
    events, dropped = [], []
    for k in sorted(merged):
        per_component: dict[str, dict[str, Any]] = {}
        for key, value in merged[k].items():
            component, variable = _split(key)
            per_component.setdefault(component, {})[variable] = value
        for component, values in per_component.items():
            if component not in kept:
                dropped.extend((times[k], f"{component}.{v}") for v in values)
                continue
            for variable, value in values.items():
                events.append(PlanEvent(k, kept.index(component), _setting(variables[component][variable], value)))
    return tuple(events), tuple(dropped)


def _input_dependencies(connections, inputs, variables, dependencies):
    """signal -> the loop inputs it depends on directly, through feedthrough (memoised)."""
    source_of = {target: source for source, target in connections}
    memo: dict[str, tuple[str, ...]] = {}

    def of_input(signal: str) -> set[str]:
        if signal in inputs:
            return {signal}
        return set(depends(source_of[signal])) if signal in source_of else set()

    def depends(signal: str) -> tuple[str, ...]:
        if signal not in memo:
            component, variable = _split(signal)
            table = variables[component]
            var = table[variable]
            deps = dependencies[component].get(variable)
            if var.causality == "output" and deps is not None:
                named = [d.name for d in deps]
            else:  # locals and outputs of unknown dependency: every input
                named = [v for v, x in table.items() if x.causality == "input"]
            found: set[str] = set()
            for name in named:
                if table[name].causality == "input":
                    found |= of_input(f"{component}.{name}")
            memo[signal] = tuple(i for i in inputs if i in found)
        return memo[signal]

    return depends
