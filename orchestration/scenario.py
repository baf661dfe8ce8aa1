"""Scenario files: a thesis figure family as data.

A scenario (``orchestration/scenarios/<id>.toml``) names FMUs and wires them,
in the spirit of FMPy's container-FMU configuration::

    id = "ch3_2_step"
    title = "..."
    thesis = "Figs. 16-17, 21-23"
    start_time = 0.0            # [s], t0 (optional, default 0): point k is at t0 + k step_size
    stop_time = 20.0            # [s], the end of the run (> start_time)
    step_size = 0.001           # [s], the communication step

    [components.plant]
    fmu = "TcpaPlant"           # fmus/build/TcpaPlant.fmu
    preset = "ch3_2"            # start values from a preset (optional)
    parameters = { y0 = 0.0 }   # explicit values (optional)

    connections = [["controller.v", "plant.v"], ...]   # source output -> target input
    record = ["controller.u_c"]                         # extra outputs to record

    [[events]]                  # set tunable parameters at a time
    time = 45.0
    set = { "plant.a0" = 0.3248 }   # or { scale = 2.32 }: 2.32 times the case's start value (start_values.py)

    [axes.controller]           # cases: the product of all axes
    PI = { "controller.anti_windup" = false }
    [axes.amplitude]
    parameter = "reference.amplitude"
    values = [1.0, 2.0]

    [metrics]                   # standard metrics of every case
    output = "plant.y"
    reference = "reference.r"
    window = [0.0, 20.0]
    extra = { min_low = { kind = "minimum", window = [10.0, 20.0] } }

    [[claims]]                  # what the thesis says, checked against the run
    thesis = "PI overshoot grows with the step amplitude (Figs. 16-17)"
    metric = "overshoot_pct"
    where = { controller = "PI" }
    check = "increasing"        # increasing | decreasing | below | above | ratio_below | ratio_above

    [[figures]]
    name = "step"
    facet = "controller"        # one PNG per value of this axis, one line per other case
    panels = [{ ylabel = "displacement [%]", signals = ["plant.y", "reference.r"], styles = ["-", "--"] }]

:func:`load_scenario` checks the structure and raises :class:`ScenarioError`
naming the file, field and value; :func:`check_interfaces` checks names
against the FMUs' model descriptions.

A component names one of this project's FMUs (``fmu = "TcpaPlant"``) or any FMU file (``fmu = "plant/X.fmu"``,
a value ending in ``.fmu``: relative to the scenario file's folder, or absolute; FMI 2.0 or 3.0), whose own
``modelDescription.xml`` is then its interface (:mod:`tcpa_fmi.orchestration.fmu_interface`).  Presets apply
only to this project's FMUs.  ``interface = "cs" | "me"`` picks the FMU's interface (default: co-simulation
where it has it); ``feedthrough = false`` asserts that no output of the FMU depends directly on its inputs
(the way out of an algebraic loop closed through an FMU that declares no output dependencies).
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.names import check_name
from tcpa_fmi.metrics import METRICS

CHECKS = ("increasing", "decreasing", "below", "above", "ratio_below", "ratio_above")


@dataclass(frozen=True)
class Component:
    """One FMU instance of a scenario."""

    name: str
    fmu: str
    """One of this project's FMUs by name (``TcpaPlant``), or the absolute path of an FMU file (``.../X.fmu``)."""
    preset: str | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    interface: str | None = None
    """``cs`` (co-simulation) or ``me`` (model exchange); None: co-simulation where the FMU has it."""
    solver: Any = None
    """A model-exchange component's :class:`tcpa_fmi.orchestration.model_exchange.Solver`; None: its defaults."""
    written: str | None = None
    """The ``fmu`` value as the scenario file writes it (for messages), if it names a file."""
    feedthrough: bool | None = None
    """False: the user asserts that no output of the FMU depends directly on its inputs (whatever its model
    description declares); None: as declared."""

    @property
    def file(self) -> Path | None:
        """The FMU file a component names by path; None for one of this project's FMUs."""
        return Path(self.fmu) if is_fmu_file(self.fmu) else None


def is_fmu_file(value: str) -> bool:
    """Whether a component's ``fmu`` names an FMU file (a value ending in ``.fmu``) rather than an own FMU."""
    return value.lower().endswith(".fmu")


@dataclass(frozen=True)
class Event:
    """Set tunable parameters (``"component.variable" -> value``) at ``time`` [s]."""

    time: float
    values: dict[str, Any]
    """The absolute values."""
    scales: dict[str, float] = field(default_factory=dict)
    """``"component.variable" -> factor`` of the entries written ``{ scale = factor }``: factor times the
    case's start value of the variable (:meth:`tcpa_fmi.orchestration.start_values.StartValues.resolve`)."""

    @property
    def targets(self) -> list[str]:
        """Every ``component.variable`` the event sets: the absolute ones, then the relative ones."""
        return [*self.values, *self.scales]


@dataclass(frozen=True)
class Case:
    """One run: its name, the axis labels it takes, and the values it sets."""

    name: str
    labels: dict[str, Any]
    settings: dict[str, Any]


@dataclass(frozen=True)
class MetricSpec:
    """A metric evaluated on ``output`` against ``reference`` over ``window`` [s]."""

    name: str
    kind: str
    window: tuple[float, float]
    output: str
    reference: str


@dataclass(frozen=True)
class Claim:
    """A thesis statement checked against the metrics of the cases."""

    thesis: str
    metric: str
    check: str
    where: dict[str, Any] = field(default_factory=dict)
    versus: dict[str, Any] = field(default_factory=dict)
    bound: float | None = None


@dataclass(frozen=True)
class Panel:
    """One subplot: signals with line styles and a y label."""

    ylabel: str
    signals: tuple[str, ...]
    styles: tuple[str, ...]


@dataclass(frozen=True)
class Figure:
    """A figure family: one PNG per value of ``facet`` (or one PNG if no facet)."""

    name: str
    panels: tuple[Panel, ...]
    facet: str | None = None
    title: str = ""


@dataclass(frozen=True)
class FraSpec:
    """A frequency response analysis: sine input ``input`` (a Reference), output ``output``.

    Attributes
    ----------
    input : str
        Reference component whose sine (offset + amplitude sin 2 pi f t) drives the plant.
    output : str
        Signal analysed, ``"component.variable"``.
    frequencies : tuple of float
        Excitation frequencies [Hz].
    conditions : tuple of (float, float)
        (amplitude A [V], offset V_off [V]) pairs.
    time_constant : float
        Slowest time constant of the plant [s], sets the settling periods.
    """

    input: str
    output: str
    frequencies: tuple[float, ...]
    conditions: tuple[tuple[float, float], ...]
    time_constant: float


@dataclass(frozen=True)
class IdentifySpec:
    """Identify G of order ``order`` from the recorded ``v`` and ``y`` signals after the run."""

    order: int
    v: str
    y: str


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario file."""

    id: str
    path: Path
    title: str
    thesis: str
    stop_time: float
    step_size: float
    components: dict[str, Component]
    connections: tuple[tuple[str, str], ...]
    record: tuple[str, ...]
    events: tuple[Event, ...]
    axes: dict[str, dict[str, dict[str, Any]]]
    metrics: tuple[MetricSpec, ...]
    claims: tuple[Claim, ...]
    figures: tuple[Figure, ...]
    notes: str = ""
    fra: FraSpec | None = None
    identify: IdentifySpec | None = None
    start_time: float = 0.0
    """t0 [s]: the communication points are t0 + k step_size, k = 0 .. (stop_time - t0) / step_size."""
    overrides: dict[str, Any] = field(default_factory=dict)
    """``"component.variable" -> value`` over presets, parameters and cases (``--set``;
    :func:`tcpa_fmi.orchestration.start_values.with_options`)."""

    def cases(self) -> list[Case]:
        """All cases: the Cartesian product of the axes (one case if there are none)."""
        if not self.axes:
            return [Case("nominal", {}, {})]
        names = list(self.axes)
        cases = []
        for combo in itertools.product(*(self.axes[n].items() for n in names)):
            labels = {n: _label_value(label) for n, (label, _) in zip(names, combo)}
            settings: dict[str, Any] = {}
            for _, values in combo:
                settings.update(values)
            name = "_".join(f"{n}-{label}" for n, (label, _) in zip(names, combo))
            cases.append(Case(name, labels, settings))
        return cases


def _label_value(label: str) -> Any:
    try:
        number = float(label)
    except ValueError:
        return label
    return int(number) if number.is_integer() else number


def _label(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


class _Reader:
    """Typed access to a TOML table that reports errors with file and field."""

    def __init__(self, path: Path, data: dict, prefix: str = ""):
        self.path, self.data, self.prefix = path, data, prefix

    def error(self, key: str, value: Any, reason: str) -> ScenarioError:
        return ScenarioError(self.path, f"{self.prefix}{key}", value, reason)

    def get(self, key: str, kind: type | tuple, default: Any = ..., required: bool = True):
        if key not in self.data:
            if default is not ...:
                return default
            raise self.error(key, None, "missing field")
        value = self.data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind in (int, float) and isinstance(value, bool)):
            names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            raise self.error(key, value, f"must be {names}")
        return value

    def only(self, allowed: tuple[str, ...]) -> None:
        """Reject fields not in ``allowed`` (catches TOML keys that landed in the wrong table)."""
        for key in self.data:
            if key not in allowed:
                raise self.error(key, self.data[key], f"unknown field (allowed here: {', '.join(allowed)})")

    def sub(self, key: str, value: dict) -> "_Reader":
        return _Reader(self.path, value, f"{self.prefix}{key}.")


def _signal(reader: _Reader, key: str, value: Any, components: dict) -> str:
    if not isinstance(value, str) or value.count(".") != 1:
        raise reader.error(key, value, "must be 'component.variable'")
    component = value.split(".")[0]
    if component not in components:
        raise reader.error(key, value, f"unknown component {component!r} (have: {', '.join(components)})")
    return value


def _window(reader: _Reader, key: str, value: Any, stop_time: float) -> tuple[float, float]:
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise reader.error(key, value, "must be [start, stop] in seconds")
    start, stop = float(value[0]), float(value[1])
    if not 0 <= start < stop <= stop_time:
        raise reader.error(key, value, f"must satisfy 0 <= start < stop <= stop_time = {stop_time}")
    return start, stop


def _component(r: _Reader, path: Path, name: str) -> Component:
    """``[components.<name>]``: ``fmu`` an own FMU's name or an FMU file (relative to the scenario's folder)."""
    fmu = written = r.get("fmu", str)
    preset = r.get("preset", str, None)
    if is_fmu_file(fmu):
        file = Path(fmu).expanduser()
        if not file.is_absolute():
            file = Path(path).parent / file
        if not file.is_file():
            raise r.error("fmu", fmu, f"no such FMU file ({file})")
        if preset is not None:
            raise r.error("preset", preset, "presets apply only to this project's FMUs (named without .fmu); set "
                                            "a foreign FMU's values with parameters = { ... }")
        fmu = str(file.resolve())
    else:
        check_name(fmu, path, f"components.{name}.fmu")
    interface = r.get("interface", str, None)
    if interface is not None and interface not in ("cs", "me"):
        raise r.error("interface", interface, "must be 'cs' (co-simulation) or 'me' (model exchange)")
    from tcpa_fmi.orchestration.model_exchange import parse_solver

    return Component(name=name, fmu=fmu, preset=preset, parameters=dict(r.get("parameters", dict, {})),
                     interface=interface, solver=parse_solver(path, name, r.data.get("solver"), interface),
                     feedthrough=r.get("feedthrough", bool, None),
                     written=written if is_fmu_file(written) else None)


def parse_scenario(path: Path, data: dict) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML ``data`` read from ``path``."""
    top = _Reader(path, data)
    top.only(("id", "title", "thesis", "notes", "start_time", "stop_time", "step_size", "components", "connections",
              "record", "events", "axes", "metrics", "claims", "figures", "fra", "identify"))
    scenario_id = check_name(top.get("id", str), path, "id")
    stop_time = top.get("stop_time", float)
    if not (math.isfinite(stop_time) and stop_time > 0):
        raise top.error("stop_time", stop_time, "must be a positive number of seconds")
    start_time = top.get("start_time", float, 0.0)
    if not (math.isfinite(start_time) and start_time < stop_time):
        raise top.error("start_time", start_time, f"must be a finite number of seconds below stop_time = {stop_time}")
    step_size = top.get("step_size", float, 0.001)
    if not (math.isfinite(step_size) and 0 < step_size <= stop_time - start_time):
        raise top.error("step_size", step_size, "must be positive and at most stop_time - start_time")

    components: dict[str, Component] = {}
    table = top.get("components", dict)
    if not table:
        raise top.error("components", table, "needs at least one component")
    for name, entry in table.items():
        if not isinstance(entry, dict):
            raise top.error(f"components.{name}", entry, "must be a table")
        check_name(name, path, "components")
        r = top.sub(f"components.{name}", entry)
        r.only(("fmu", "preset", "parameters", "interface", "solver", "feedthrough"))
        components[name] = _component(r, path, name)

    connections = []
    for i, pair in enumerate(top.get("connections", list, [])):
        key = f"connections[{i}]"
        if not (isinstance(pair, list) and len(pair) == 2):
            raise top.error(key, pair, "must be [source, target]")
        connections.append((_signal(top, key, pair[0], components), _signal(top, key, pair[1], components)))
    targets = [t for _, t in connections]
    for t in targets:
        if targets.count(t) > 1:
            raise top.error("connections", t, "input connected more than once")
    record = tuple(_signal(top, "record", s, components) for s in top.get("record", list, []))

    events = []
    for i, entry in enumerate(top.get("events", list, [])):
        r = top.sub(f"events[{i}]", entry if isinstance(entry, dict) else {})
        r.only(("time", "set"))
        time = r.get("time", float)
        if not start_time <= time <= stop_time:
            raise r.error("time", time, f"must lie in [start_time = {start_time}, stop_time = {stop_time}]")
        values = r.get("set", dict)
        for key in values:
            _signal(r, "set", key, components)
        events.append(Event(time, dict(values)))
    events = [_relative(top.sub(f"events[{i}].set", e.values), e) for i, e in enumerate(events)]

    axes: dict[str, dict[str, dict[str, Any]]] = {}
    for name, entry in top.get("axes", dict, {}).items():
        r = top.sub(f"axes.{name}", entry if isinstance(entry, dict) else {})
        if not isinstance(entry, dict) or not entry:
            raise top.error(f"axes.{name}", entry, "must be a non-empty table")
        check_name(name, path, "axes")
        if "parameter" in entry:
            target = _signal(r, "parameter", r.get("parameter", str), components)
            values = r.get("values", list)
            if not values:
                raise r.error("values", values, "must not be empty")
            axes[name] = {check_name(_label(v), path, f"axes.{name}.values"): {target: v} for v in values}
        else:
            variants = {}
            for label, settings in entry.items():
                check_name(label, path, f"axes.{name}")
                if not isinstance(settings, dict):
                    raise r.error(label, settings, "must be a table of 'component.variable' = value")
                for key in settings:
                    _signal(r.sub(label, settings), key, key, components)
                variants[label] = dict(settings)
            axes[name] = variants

    metrics = []
    if "metrics" in data:
        r = top.sub("metrics", top.get("metrics", dict))
        r.only(("output", "reference", "window", "extra"))
        output = _signal(r, "output", r.get("output", str), components)
        reference = _signal(r, "reference", r.get("reference", str), components)
        window = _window(r, "window", r.get("window", list, [0.0, stop_time]), stop_time)
        for kind in ("overshoot_pct", "rmse", "rise_time_s", "settling_time_s", "max_error"):
            metrics.append(MetricSpec(kind, kind, window, output, reference))
        for name, spec in r.get("extra", dict, {}).items():
            check_name(name, path, "metrics.extra")
            e = r.sub(f"extra.{name}", spec if isinstance(spec, dict) else {})
            e.only(("kind", "window", "output", "reference"))
            kind = e.get("kind", str)
            if kind not in METRICS:
                raise e.error("kind", kind, f"unknown metric (known: {', '.join(METRICS)})")
            metrics.append(MetricSpec(
                name, kind, _window(e, "window", e.get("window", list, list(window)), stop_time),
                _signal(e, "output", e.get("output", str, output), components),
                _signal(e, "reference", e.get("reference", str, reference), components),
            ))
    metric_names = {m.name for m in metrics}

    claims = []
    for i, entry in enumerate(top.get("claims", list, [])):
        r = top.sub(f"claims[{i}]", entry if isinstance(entry, dict) else {})
        r.only(("thesis", "metric", "check", "where", "versus", "bound"))
        metric = r.get("metric", str)
        if metric not in metric_names:
            raise r.error("metric", metric, f"not a metric of this scenario ({', '.join(sorted(metric_names))})")
        check = r.get("check", str)
        if check not in CHECKS:
            raise r.error("check", check, f"must be one of {', '.join(CHECKS)}")
        where = dict(r.get("where", dict, {}))
        versus = dict(r.get("versus", dict, {}))
        for key in list(where) + list(versus):
            if key not in axes:
                raise r.error("where", key, f"not an axis of this scenario ({', '.join(axes) or 'none'})")
        bound = r.get("bound", float, None)
        if check != "increasing" and check != "decreasing" and bound is None:
            raise r.error("bound", None, f"check {check!r} needs a bound")
        if check.startswith("ratio") and not versus:
            raise r.error("versus", None, f"check {check!r} needs 'versus'")
        claims.append(Claim(r.get("thesis", str), metric, check, where, versus, bound))

    figures = []
    for i, entry in enumerate(top.get("figures", list, [])):
        r = top.sub(f"figures[{i}]", entry if isinstance(entry, dict) else {})
        r.only(("name", "facet", "title", "panels"))
        facet = r.get("facet", str, None)
        if facet is not None and facet not in axes:
            raise r.error("facet", facet, "not an axis of this scenario")
        panels = []
        for j, p in enumerate(r.get("panels", list)):
            pr = r.sub(f"panels[{j}]", p if isinstance(p, dict) else {})
            pr.only(("ylabel", "signals", "styles"))
            signals = tuple(_signal(pr, "signals", s, components) for s in pr.get("signals", list))
            styles = tuple(pr.get("styles", list, ["-"] * len(signals)))
            if len(styles) != len(signals):
                raise pr.error("styles", list(styles), "needs one style per signal")
            panels.append(Panel(pr.get("ylabel", str, ""), signals, styles))
        name = check_name(r.get("name", str), path, f"figures[{i}].name")
        figures.append(Figure(name, tuple(panels), facet, r.get("title", str, "")))

    fra = None
    if "fra" in data:
        r = top.sub("fra", top.get("fra", dict))
        r.only(("input", "output", "f_min", "f_max", "n", "conditions", "time_constant"))
        source = r.get("input", str)
        if source not in components:
            raise r.error("input", source, "not a component")
        f_min, f_max = r.get("f_min", float), r.get("f_max", float)
        n = r.get("n", int)
        if not (0 < f_min < f_max and n >= 2):
            raise r.error("f_min", [f_min, f_max, n], "need 0 < f_min < f_max and n >= 2")
        conditions = []
        for pair in r.get("conditions", list):
            if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(x, (int, float)) for x in pair)
                    and pair[0] > 0):
                raise r.error("conditions", pair, "each condition is [amplitude > 0, offset] in volts")
            conditions.append((float(pair[0]), float(pair[1])))
        time_constant = r.get("time_constant", float)
        if not time_constant > 0:
            raise r.error("time_constant", time_constant, "must be > 0")
        import numpy as np

        fra = FraSpec(source, _signal(r, "output", r.get("output", str), components),
                      tuple(float(f) for f in np.logspace(np.log10(f_min), np.log10(f_max), n)),
                      tuple(conditions), time_constant)

    identify = None
    if "identify" in data:
        r = top.sub("identify", top.get("identify", dict))
        r.only(("order", "v", "y"))
        order = r.get("order", int)
        if order not in (1, 2, 3):
            raise r.error("order", order, "must be 1, 2 or 3")
        identify = IdentifySpec(order, _signal(r, "v", r.get("v", str), components),
                                _signal(r, "y", r.get("y", str), components))

    return Scenario(
        id=scenario_id, path=path, title=top.get("title", str, scenario_id), thesis=top.get("thesis", str, ""),
        stop_time=stop_time, step_size=step_size, components=components, connections=tuple(connections),
        record=record, events=tuple(sorted(events, key=lambda e: e.time)), axes=axes,
        metrics=tuple(metrics), claims=tuple(claims), figures=tuple(figures), notes=top.get("notes", str, ""),
        fra=fra, identify=identify, start_time=start_time,
    )


def _relative(reader: _Reader, event: Event) -> Event:
    """``event`` with its ``{ scale = f }`` entries moved to :attr:`Event.scales` (resolved per case, against
    the case's own start value: :mod:`tcpa_fmi.orchestration.start_values`)."""
    scales = {}
    for key, value in event.values.items():
        if isinstance(value, dict):
            if set(value) != {"scale"} or isinstance(value["scale"], bool) \
                    or not isinstance(value["scale"], (int, float)) or not math.isfinite(value["scale"]):
                raise reader.error(key, value, "must be a number or { scale = FACTOR } (a finite factor)")
            scales[key] = float(value["scale"])
    if not scales:
        return event
    return Event(event.time, {k: v for k, v in event.values.items() if k not in scales}, scales)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by id (``"ch3_2_step"``) or a scenario file by path.

    Raises
    ------
    ScenarioError
        If the file is missing, not TOML, or a field is missing or invalid.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = Path(str(resources.files("tcpa_fmi.orchestration").joinpath("scenarios", f"{name_or_path}.toml")))
        if not path.is_file():
            raise ScenarioError(name_or_path, "id", str(name_or_path),
                                f"no such scenario (known: {', '.join(available_scenarios())})")
    if not path.is_file():
        raise ScenarioError(path, "file", str(path), "does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(path, "file", str(path), f"not valid TOML: {exc}") from exc
    return parse_scenario(path, data)


def find_case(scenario: Scenario, case: Case | str | None, option: str = "case",
              error: type[ScenarioError] = ScenarioError) -> Case:
    """The case of ``scenario`` named ``case`` (a :class:`Case` is returned as is; None: the first).

    Raises
    ------
    ScenarioError
        (or ``error``) naming ``option`` and the value if no case has that name; the message lists the cases.
    """
    cases = scenario.cases()
    if case is None:
        return cases[0]
    if isinstance(case, Case):
        return case
    for candidate in cases:
        if candidate.name == case:
            return candidate
    raise error(scenario.path, option, case,
                f"no such case of scenario {scenario.id} (have: {', '.join(c.name for c in cases)})")


def available_scenarios() -> list[str]:
    """Ids of the scenarios shipped in ``orchestration/scenarios``."""
    folder = resources.files("tcpa_fmi.orchestration").joinpath("scenarios")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _owner(signal: str) -> str:
    return signal.split(".")[0]


def check_interfaces(scenario: Scenario, interfaces: dict[str, Any]) -> list[str]:
    """Problems with the names a scenario uses, given each component's FMU interface.

    Every variable a field names must exist (else the closest names the FMU has are suggested), have the
    causality the field needs (connections: output to input; ``record`` and metrics: output or local;
    ``parameters`` and axes: parameter; events: a tunable parameter or an input), and a supported kind
    (:meth:`tcpa_fmi.orchestration.fmu_interface.FmuInterface.unsupported`).  A connection joins two Float64
    (FMI 2.0 Real) variables of one declared unit (or undeclared on either end) where an end is a foreign FMU
    (this project's Reference is a generic source whose unit is a label: it drives a plant's voltage too).

    Parameters
    ----------
    scenario : Scenario
    interfaces : dict
        Component name -> :class:`tcpa_fmi.orchestration.fmu_interface.FmuInterface` of its FMU.

    Returns
    -------
    list of str
        One message per problem, naming the file, field and value.
    """
    problems = []

    def var(field_name: str, signal: str, causalities: tuple[str, ...]):
        component, variable = signal.split(".")
        fmu = interfaces[component]
        if variable not in fmu.variables:
            close = fmu.closest(variable, causalities) or fmu.closest(variable)
            hint = f" (closest: {', '.join(close)})" if close else ""
            problems.append(f"{scenario.path}: {field_name} = {signal!r}: {fmu.label} has no variable "
                            f"{variable!r}{hint}")
            return None
        found = fmu.variables[variable]
        if found.causality not in causalities:
            close = [n for n in fmu.closest(variable, causalities)]
            hint = f" (of those: {', '.join(close)})" if close else ""
            problems.append(f"{scenario.path}: {field_name} = {signal!r}: {variable} is a {found.causality}, "
                            f"expected {' or '.join(causalities)}{hint}")
            return None
        reason = fmu.unsupported(variable)
        if reason:
            problems.append(f"{scenario.path}: {field_name} = {signal!r}: {reason}")
            return None
        return found

    for name, component in scenario.components.items():
        if name not in interfaces:
            problems.append(f"{scenario.path}: components.{name}.fmu = {component.fmu!r}: unknown FMU")
            continue
        for key in component.parameters:
            var(f"components.{name}.parameters", f"{name}.{key}", ("parameter",))
    if problems:
        return problems
    for i, (source, target) in enumerate(scenario.connections):
        out, into = var(f"connections[{i}]", source, ("output",)), var(f"connections[{i}]", target, ("input",))
        if out is None or into is None:
            continue
        ends = f"{scenario.path}: connections[{i}] = [{source!r}, {target!r}]"
        if out.kind != into.kind:
            problems.append(f"{ends}: {source} is a {out.type} ({out.kind}), {target} a {into.type} ({into.kind}): "
                            f"a connection joins variables of one type")
        elif out.kind != "Float64":
            problems.append(f"{ends}: both ends are {out.kind}; the master connects Float64 (FMI 2.0 Real) "
                            f"variables only")
        elif out.unit and into.unit and out.unit != into.unit and not (interfaces[_owner(source)].own
                                                                       and interfaces[_owner(target)].own):
            problems.append(f"{ends}: {source} is in [{out.unit}], {target} in [{into.unit}]: a connection joins "
                            f"variables of one unit")
    for signal in scenario.record:
        var("record", signal, ("output", "local"))
    for i, event in enumerate(scenario.events):
        for key in event.targets:
            found = var(f"events[{i}].set", key, ("parameter", "input"))
            if found is not None and found.causality == "parameter" and found.variability != "tunable":
                problems.append(f"{scenario.path}: events[{i}].set = {key!r}: {found.name} is a {found.variability} "
                                f"parameter; an event sets only tunable parameters and inputs")
    for axis, variants in scenario.axes.items():
        for label, settings in variants.items():
            for key in settings:
                var(f"axes.{axis}.{label}", key, ("parameter",))
    for m in scenario.metrics:
        for signal in (m.output, m.reference):
            var(f"metrics.{m.name}", signal, ("output", "local"))
    return problems
