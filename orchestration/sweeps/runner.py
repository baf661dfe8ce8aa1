"""One thread's runs of a sweep's samples: :class:`SampleRunner`, a Master running (case, sampled values) to
the scenario's metrics.

Each case's plan is made once and a sample only replaces the varied start values in it; every run records
only the signals the metrics read (:func:`sweep_scenario`), into one rows buffer reused by every run, and
the metrics are computed from those rows (in C on the C loop:
:class:`~tcpa_fmi.orchestration.native_loop.window_metrics.NativeWindowMetrics`, equal to
:func:`tcpa_fmi.metrics.window_metrics` bit for bit; their error arrays in buffers reused too).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from tcpa_fmi.metrics import Scratch, window_metrics
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.native_loop.window_metrics import NativeWindowMetrics
from tcpa_fmi.orchestration.plan import LoopPlan
from tcpa_fmi.orchestration.scenario import Case, Scenario
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError


def sweep_scenario(scenario: Scenario) -> Scenario:
    """The scenario as a sweep runs it: recording only the signals the loop connects and the metrics read
    (no ``record``, no figures); the same runs otherwise."""
    return dataclasses.replace(scenario, record=(), figures=())


@dataclass(frozen=True)
class _Template:
    """A case's plan made once, and where each varied start value sits in it: target -> (component, start)."""

    plan: LoopPlan
    places: dict[str, tuple[int, int]]
    by_component: dict[int, tuple[tuple[str, int], ...]] = field(default_factory=dict)
    """Component index -> the (target, start index) of its varied start values."""


def _replaced(instance: Any, **changes: Any) -> Any:
    """:func:`dataclasses.replace` of a dataclass whose fields are all ``__init__`` fields and in its
    ``__dict__`` (one constructor call, without replace's per-field lookups: a sample's plan makes several)."""
    return type(instance)(**{**instance.__dict__, **changes})


class _PythonMetrics:
    """:class:`~tcpa_fmi.orchestration.native_loop.window_metrics.NativeWindowMetrics`'s ``bind`` by
    :func:`tcpa_fmi.metrics.window_metrics` (the Python loop's runs)."""

    def __init__(self, kinds: list[str]):
        self.kinds = kinds

    def bind(self, time: np.ndarray, rows: np.ndarray, window: slice, output: int, reference: int,
             scratch: Scratch | None = None) -> Callable[[], list[float]]:
        t, y, r = time[window], rows[window, output], rows[window, reference]
        return lambda: window_metrics(self.kinds, t, y, r, scratch)


class SampleRunner:
    """One thread's :class:`~tcpa_fmi.orchestration.master.Master` for a job, running (case, sampled values) to metrics.

    Each case's plan is made once (:meth:`Master.plan`); a sample replaces the varied parameters' start
    values in it, which is the plan :meth:`Master.plan` would make for the sample, unless an event of the
    scenario scales a varied parameter (its value is relative to the start value): then every sample's
    plan is made in full.  Every run records the metrics' signals only, into one buffer.

    Parameters
    ----------
    scenario : Scenario
    folder : Path
        Folder of the FMUs.
    """

    def __init__(self, scenario: Scenario, folder: Path):
        self.scenario = scenario
        self.master = Master(sweep_scenario(scenario), folder)
        self._signals = list(dict.fromkeys(sig for m in scenario.metrics for sig in (m.output, m.reference)))
        self._scaled = {key for event in scenario.events for key in event.scales}
        self._templates: dict[str, _Template] = {}
        self._rows: np.ndarray | None = None
        self._scratch = Scratch()
        # the metrics grouped by (output, reference, window): each group shares its window's step and error
        groups: dict[tuple[str, str, tuple[float, float]], list[tuple[int, str]]] = {}
        for i, spec in enumerate(scenario.metrics):
            groups.setdefault((spec.output, spec.reference, tuple(spec.window)), []).append((i, spec.kind))
        self._groups = [(key, [i for i, _ in members], [kind for _, kind in members])
                        for key, members in groups.items()]
        self._windows: list[slice] | None = None  # each group's window in the run's time, found on the first run
        self._bound: tuple[np.ndarray, np.ndarray, list[Callable[[], Any]]] | None = None
        """(time, rows, each window's metrics bound to them): made again where a run's arrays are others."""
        self._names = [spec.name for spec in scenario.metrics]

    @property
    def metric_names(self) -> list[str]:
        """The scenario's metrics, in the order of :meth:`run`'s values."""
        return self._names

    def plan(self, case: Case, values: dict[str, float]) -> LoopPlan:
        """The plan of ``case`` with the start values ``values`` (``component.parameter -> value``), recording
        only the metrics' signals."""
        if any(target in self._scaled for target in values):
            return self._recording(self.master.plan(Case(case.name, case.labels, {**case.settings, **values})))
        template = self._templates.get(case.name)
        if template is None or set(template.places) != set(values):
            template = self._template(case, values)
            self._templates[case.name] = template
        components = list(template.plan.components)
        for c, varied in template.by_component.items():
            entry = components[c]
            starts = list(entry.starts)
            for target, i in varied:
                starts[i] = _replaced(starts[i], value=float(values[target]))
            components[c] = _replaced(entry, starts=tuple(starts))
        return _replaced(template.plan, components=tuple(components))

    def _template(self, case: Case, values: dict[str, float]) -> _Template:
        plan = self._recording(self.master.plan(Case(case.name, case.labels, {**case.settings, **values})))
        places = {}
        for target in values:
            component, parameter = target.split(".")
            c = next(c for c, entry in enumerate(plan.components) if entry.name == component)
            i = next(i for i, setting in enumerate(plan.components[c].starts) if setting.variable == parameter)
            if plan.components[c].starts[i].type != "R":
                raise SweepOptionError("--vary", target, "is not a Real parameter")
            places[target] = (c, i)
        by_component: dict[int, list[tuple[str, int]]] = {}
        for target, (c, i) in places.items():
            by_component.setdefault(c, []).append((target, i))
        return _Template(plan, places, {c: tuple(varied) for c, varied in by_component.items()})

    def _recording(self, plan: LoopPlan) -> LoopPlan:
        """``plan`` recording the metrics' signals only, in :attr:`_signals` order."""
        outputs = {o.name: o for o in plan.outputs}
        return dataclasses.replace(plan, outputs=tuple(outputs[name] for name in self._signals))

    def run(self, case: Case, values: dict[str, float]) -> np.ndarray:
        """Co-simulate ``case`` with ``values``; its metrics, in :attr:`metric_names` order.

        Raises
        ------
        SimulationError
            If the run fails (the FMUs are left in their error state: :meth:`recover`).
        """
        s = self.scenario
        n_steps = int(round((s.stop_time - s.start_time) / s.step_size))
        if self._rows is None or self._rows.shape != (n_steps + 1, len(self._signals)):
            self._rows = np.empty((n_steps + 1, len(self._signals)), dtype=np.float64)
        time, rows = self.master.run_plan(self.plan(case, values), rows=self._rows)
        if self._windows is None:  # every run has the same time grid
            half = s.step_size / 2
            column = {name: j for j, name in enumerate(self._signals)}
            # each group: its window as a slice of the sorted time (the samples of results.case_metrics' mask),
            # the columns of its output and reference, where its values go (a slice where they are contiguous)
            self._windows = [(slice(int(np.searchsorted(time, start - half, "left")),
                                    int(np.searchsorted(time, stop + half, "right"))),
                              column[output], column[reference],
                              slice(places[0], places[-1] + 1) if places == list(range(places[0], places[-1] + 1))
                              else places, kinds)
                             for (output, reference, (start, stop)), places, kinds in self._groups]
        if self._bound is None or self._bound[0] is not time or self._bound[1] is not rows:
            self._bound = (time, rows, [self._metrics_of(kinds).bind(time, rows, window, j_output, j_reference,
                                                                     self._scratch)
                                        for window, j_output, j_reference, _, kinds in self._windows])
        out = np.empty(len(self._names))
        for (_, _, _, places, _), compute in zip(self._windows, self._bound[2]):
            out[places] = compute()
        return out

    def _metrics_of(self, kinds: list[str]) -> Any:
        """The metrics ``kinds`` of a window: in C on the C loop (window_metrics.c), else by
        :func:`tcpa_fmi.metrics.window_metrics`."""
        library = self.master.native_library
        return NativeWindowMetrics(library, kinds) if library is not None else _PythonMetrics(kinds)

    def recover(self) -> None:
        """After a failed run: ``fmi2Reset`` out of the error state.

        Raises
        ------
        SimulationError
            If an FMU refuses the reset.
        """
        self.master.reset()

    def close(self) -> None:
        self.master.close()
