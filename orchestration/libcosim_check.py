"""Run a scenario in a second co-simulation engine: the Open Simulation Platform's libcosim.

:func:`run_with_libcosim` builds a libcosim execution (through the
``libcosimpy`` package) from a :class:`~tcpa_fmi.orchestration.scenario.Scenario`: one
local slave per component, one libcosim connection per scenario connection,
the start values of :meth:`Master.start_values <tcpa_fmi.orchestration.master.Master.start_values>`
as libcosim initial values, and the scenario's events as override-manipulator
values.  It returns the same columns as :meth:`Master.run_case
<tcpa_fmi.orchestration.master.Master.run_case>`, recorded by a libcosim time-series
observer, so the two engines can be compared signal by signal.

libcosim's fixed-step algorithm is Jacobi-style: in a communication step every
slave steps with the inputs transferred at the end of the previous step, and
after the step the outputs are read and transferred for the next one.  An
output that depends on the state only (a plant's ``y``) therefore reaches its
target at the same communication point as in the Gauss-Seidel
:class:`~tcpa_fmi.orchestration.master.Master`, but an output with direct feedthrough
(a controller's ``v`` from ``r`` and ``y``) is read after the step, i.e. it
was computed from the inputs of one step earlier: each feedthrough connection
adds one step h of delay (see ``tests/orchestration/test_libcosim_check.py``
for the band this implies).

libcosim loads each FMU's shared library in this process, so the pythonfmu
FMUs run on this interpreter; import SciPy before calling this function (as
:mod:`tcpa_fmi.orchestration.master` does on import) for the reason given there.
"""

from __future__ import annotations

import logging
from ctypes import c_double, c_int, c_int64, c_size_t, c_uint32
from pathlib import Path
from typing import Any

import numpy as np

from tcpa_fmi.orchestration.errors import SimulationError, plain
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import Case, Scenario

logger = logging.getLogger(__name__)

NANOSECONDS = 1_000_000_000
"""libcosim counts time in integer nanoseconds."""


def _libcosim():
    """Import libcosimpy lazily: it is an optional dependency of the portability checks."""
    from libcosimpy import CosimEnums, CosimExecution, CosimLogging, CosimManipulator, CosimObserver, CosimSlave
    from libcosimpy._internal import get_last_error_message, libcosimc, wrap_function

    return {
        "enums": CosimEnums, "execution": CosimExecution.CosimExecution,
        "logging": CosimLogging, "manipulator": CosimManipulator.CosimManipulator,
        "observer": CosimObserver.CosimObserver, "slave": CosimSlave.CosimLocalSlave,
        "last_error": get_last_error_message, "lib": libcosimc, "wrap": wrap_function,
    }


def run_with_libcosim(scenario: Scenario, case: Case, fmu_dir: Path,
                      stop_time: float | None = None) -> np.ndarray:
    """Co-simulate one case of ``scenario`` with libcosim's fixed-step algorithm.

    Parameters
    ----------
    scenario : Scenario
        The scenario: components, connections, events and step size h [s].
    case : Case
        The case whose values are set before initialisation.
    fmu_dir : Path
        Folder holding ``<Name>.fmu`` for every FMU the scenario names.
    stop_time : float, optional
        End of the run [s]; default the scenario's ``stop_time``.

    Returns
    -------
    numpy.ndarray
        Structured array with ``time`` [s] and the columns of
        :meth:`Master.run_case <tcpa_fmi.orchestration.master.Master.run_case>`
        (``"component.variable"``), one row per communication point
        t_k = k h, k = 0 .. round(stop_time / h).

    Raises
    ------
    MissingFmuError, ScenarioError
        As :class:`~tcpa_fmi.orchestration.master.Master` (the scenario is checked by it).
    SimulationError
        If libcosim refuses a slave, a connection or a value, or a step fails;
        the message carries libcosim's last error.
    """
    cosim = _libcosim()
    h = scenario.step_size
    stop_time = scenario.stop_time if stop_time is None else stop_time
    n_steps = int(round(stop_time / h))
    with Master(scenario, fmu_dir) as master:
        start = master.start_values(case)
        columns = list(master.columns)

    cosim["logging"].log_output_level(cosim["logging"].CosimLogLevel.WARNING)
    step_ns = int(round(h * NANOSECONDS))
    execution = cosim["execution"].from_step_size(step_ns)
    slaves, index, variables = [], {}, {}
    for name, component in scenario.components.items():
        slave = cosim["slave"](str(Path(fmu_dir) / f"{component.fmu}.fmu"), name)
        slaves.append(slave)
        index[name] = execution.add_local_slave(slave)
        if index[name] < 0:
            raise SimulationError(f"libcosim: cannot add {name} ({component.fmu}.fmu): {cosim['last_error']()}")
        variables[name] = {v.name.decode(): v for v in execution.slave_variables(index[name])}

    def lookup(signal: str):
        component, variable = signal.split(".")
        return index[component], variables[component][variable]

    types = cosim["enums"].CosimVariableType
    connect = {types.REAL.value: execution.connect_real_variables,
               types.INTEGER.value: execution.connect_integer_variables,
               types.BOOLEAN.value: execution.connect_boolean_variables,
               types.STRING.value: execution.connect_string_variables}
    for source, target in scenario.connections:
        (i_src, v_src), (i_dst, v_dst) = lookup(source), lookup(target)
        if connect[v_src.type](i_src, v_src.reference, i_dst, v_dst.reference) < 0:
            raise SimulationError(f"libcosim: cannot connect {source} -> {target}: {cosim['last_error']()}")

    initial = {types.REAL.value: lambda i, vr, x: execution.real_initial_value(i, vr, float(x)),
               types.INTEGER.value: lambda i, vr, x: execution.integer_initial_value(i, vr, int(x)),
               types.BOOLEAN.value: lambda i, vr, x: execution.boolean_initial_value(i, vr, bool(x)),
               types.STRING.value: lambda i, vr, x: execution.string_initial_value(i, vr, str(x))}
    for name, values in start.items():
        for variable, value in values.items():
            i, var = lookup(f"{name}.{variable}")
            if not initial[var.type](i, var.reference, value):
                raise SimulationError(f"libcosim: cannot set initial value {name}.{variable} = {plain(value)!r}: "
                                      f"{cosim['last_error']()}")

    observer = cosim["observer"].create_time_series(buffer_size=n_steps + 2)  # default holds 10 000 samples
    execution.add_observer(observer)
    for signal in columns:
        i, var = lookup(signal)
        observer.start_time_series(i, var.reference, types.REAL)

    manipulator = cosim["manipulator"].create_override()
    execution.add_manipulator(manipulator)
    events: dict[int, dict[str, Any]] = {}
    for event in scenario.events:
        k = int(np.ceil(event.time / h - 1e-9))
        if k < n_steps:
            events.setdefault(k, {}).update(event.values)

    done = 0
    for k in sorted(events) + [n_steps]:
        if k > done and not execution.step(k - done):
            raise SimulationError(f"libcosim: step failed between t = {done * h:g} s and {k * h:g} s: "
                                  f"{cosim['last_error']()}")
        done = max(done, k)
        if k in events:
            _override(manipulator, lookup, events[k], types)

    result = np.empty(n_steps + 1, dtype=[("time", np.float64)] + [(c, np.float64) for c in columns])
    result["time"] = np.arange(n_steps + 1) * h
    for signal in columns:
        result[signal] = _samples(cosim, observer, *lookup(signal), n_steps + 1, signal)
    del execution, manipulator, observer, slaves  # destroy the execution (and free the FMUs) now
    return result


def _override(manipulator, lookup, values: dict[str, Any], types) -> None:
    """Set ``"component.variable" -> value`` from the next step on (libcosim's override manipulator)."""
    setters = {types.REAL.value: (manipulator.slave_real_values, float),
               types.INTEGER.value: (manipulator.slave_integer_values, int),
               types.BOOLEAN.value: (manipulator.slave_boolean_values, bool),
               types.STRING.value: (manipulator.slave_string_values, str)}
    for key, value in values.items():
        i, var = lookup(key)
        setter, convert = setters[var.type]
        if not setter(i, [var.reference], [convert(value)]):
            raise SimulationError(f"libcosim: cannot override {key} = {plain(value)!r}")


def _samples(cosim: dict, observer, slave_index: int, variable, count: int, signal: str) -> np.ndarray:
    """Samples of steps 0 .. count - 1 of a time-series observer.

    Calls ``cosim_observer_slave_get_real_samples`` directly: libcosimpy 0.0.6's
    ``time_series_real_samples`` trims its result by the number of zero step
    numbers and so drops the last sample whenever step 0 is among them.
    """
    get_samples = cosim["wrap"](
        lib=cosim["lib"](), funcname="cosim_observer_slave_get_real_samples",
        argtypes=[type(observer.ptr()), c_int, c_uint32, c_int64, c_size_t,
                  c_double * count, c_int64 * count, c_int64 * count],
        restype=c_int64)
    values, steps, times = (c_double * count)(), (c_int64 * count)(), (c_int64 * count)()
    got = get_samples(observer.ptr(), slave_index, variable.reference, 0, count, values, steps, times)
    if got != count or list(steps) != list(range(count)):
        raise SimulationError(f"libcosim: observer returned {got} samples of {signal}, expected steps 0 .. {count - 1}: "
                              f"{cosim['last_error']()}")
    return np.frombuffer(values, dtype=np.float64).copy()
