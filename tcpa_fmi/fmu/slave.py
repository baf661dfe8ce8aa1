"""Shared pythonfmu slave base class: a variable table in, FMI plumbing out.

A concrete slave (``fmus/<Name>/<Name>.py``) names its ``interface``, the
plain-data table of :mod:`tcpa_fmi.fmu.interfaces` (variables, the preset it
takes its parameter start values from, description), and implements four
hooks that call the model code of :mod:`tcpa_fmi`:

``configure()``
    Build the model's parameter object from the parameter variables and
    return the list of problems (empty if valid).  Called at the end of
    initialisation and whenever a parameter is set afterwards.  The default
    builds ``params_class`` from the variables of the same names, checks it
    with ``parameter_problems`` and, if valid, keeps it as ``self._params``
    and calls ``prepare``.
``restart()``
    Put the model in its initial state (after the first ``configure``).
``outputs()``
    Compute the outputs from the state and the current inputs.  It runs
    lazily: after a step or a set, on the next get (so direct feedthrough is
    visible right after ``fmi2SetReal``) or before the next step, whichever
    comes first, so a step costs one evaluation, not two.
``advance(t, h)``
    Move the state from t to t + h with the inputs held.

One behaviour per model: a discrete block (``interface.sampled``, the
controllers) samples at its own ``Ts`` whatever the communication step.  A
``do_step`` of h = k Ts (h/Ts within 1e-9 of an integer k >= 1) runs k
samples, each ``outputs()`` then ``advance(t_i, Ts)`` with the inputs held;
another h is refused with a logged error.  A continuous model is advanced
once, exactly over h.

Invalid parameters are logged with status error, each message naming the
parameter, and then raised as :class:`~tcpa_fmi.errors.ParameterError`;
pythonfmu turns the exception into an error return of the FMI call (status
fatal: pythonfmu has no other error path), so an importer sees the failure at
initialisation instead of a NaN.  Non-finite inputs are rejected the same way
when they are set, and a communication step that is not a whole number of a
discrete block's sample periods when it is asked for.

The value getters and setters go through one list of names indexed by value
reference instead of pythonfmu's per-variable closures, which keeps the cost
of a call small in a 1 ms co-simulation.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any, Callable, ClassVar

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from tcpa_fmi.errors import ParameterError
from tcpa_fmi.fmu.variables import (PARAMETERS_FILE, FmuInterface, Variable, sample_period_problems, samples_per_step,
                                    step_size_problem)
from tcpa_fmi.presets import load_preset

__all__ = ["PARAMETERS_FILE", "STEP_SIZE", "LtiSlave", "ModelSlave", "read_start_values"]

STEP_SIZE = 0.001
"""Default communication step [s]: the thesis's 1 ms controller sample time."""

_RELEASED_BY_PYTHONFMU: list[tuple] = []
"""Extra references handed to pythonfmu's error path (see :meth:`ModelSlave._fail`)."""

_PYTHONFMU_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CONVERT = {"Real": float, "Integer": int, "Boolean": bool, "String": str}


def read_start_values(resources: str | None, preset: str, table: str) -> dict[str, Any]:
    """Parameter start values: the FMU's ``parameters.toml`` if present, else the named preset.

    Parameters
    ----------
    resources : str or None
        The FMU's resources folder (pythonfmu's ``resources`` argument).
    preset, table : str
        Default preset name and table, used when no ``parameters.toml`` exists
        (a slave instantiated from source, e.g. in tests).
    """
    if resources:
        path = Path(resources) / PARAMETERS_FILE
        if path.is_file():
            return tomllib.loads(path.read_text(encoding="utf-8")).get(table, {})
    return load_preset(preset, table)


class ModelSlave(Fmi2Slave):
    """Base class of every tcpa-fmi FMU slave (see the module docstring)."""

    interface: ClassVar[FmuInterface]
    """The FMU's variable table (:mod:`tcpa_fmi.fmu.interfaces`)."""
    variables: ClassVar[tuple[Variable, ...]] = ()
    preset: ClassVar[tuple[str, str]] = ("ch3_2", "plant")
    """(preset name, table) the parameter start values come from."""
    stop_time: ClassVar[float] = 20.0
    """DefaultExperiment stop time [s]."""
    description: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs):
        """Copy the interface's declarations onto the class (pythonfmu and callers read them there)."""
        super().__init_subclass__(**kwargs)
        interface = cls.__dict__.get("interface")
        if interface is not None:
            cls.variables = interface.variables
            cls.preset = interface.preset
            cls.stop_time = interface.stop_time
            cls.description = interface.description
            cls.continuous_states = interface.continuous_states
            cls.event_indicators = interface.event_indicators

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=self.stop_time, step_size=STEP_SIZE)
        starts = read_start_values(kwargs.get("resources"), *self.preset)
        self._names = [var.name for var in self.variables]
        self._kinds = [var.causality for var in self.variables]
        self._fixed = [var.causality == "parameter" and not var.tunable for var in self.variables]
        self._real_outputs = [var.name for var in self.variables if var.causality == "output" and var.type == "Real"]
        self._live = False
        self._now = 0.0
        self._initializing = False
        self._stale = False
        for var in self.variables:
            value = starts.get(var.name, var.start) if var.causality == "parameter" else var.start
            setattr(self, var.name, _CONVERT[var.type](value))
            self.register_variable(self._pythonfmu_variable(var), nested=False)

    @staticmethod
    def _pythonfmu_variable(var: Variable):
        causality = getattr(Fmi2Causality, var.causality)
        options: dict[str, Any] = {"causality": causality, "description": var.full_description}
        if var.causality == "parameter":
            options["variability"] = Fmi2Variability.tunable if var.tunable else Fmi2Variability.fixed
            options["initial"] = Fmi2Initial.exact
        elif var.type != "Real":
            options["variability"] = Fmi2Variability.discrete
        return _PYTHONFMU_TYPES[var.type](var.name, **options)

    # -- hooks for the concrete slave -------------------------------------------------

    params_class: ClassVar[type | None] = None
    """The model's parameter dataclass, built by :meth:`configure` from the variables of its field names."""

    def parameters(self, cls: type, **renamed: str):
        """The dataclass ``cls`` built from the variables named like its fields (``renamed``: field -> variable)."""
        return cls(**{f.name: getattr(self, renamed.get(f.name, f.name)) for f in dataclasses.fields(cls) if f.init})

    def make_params(self):
        """The model's parameter object (default: :attr:`params_class` from the variables)."""
        return self.parameters(self.params_class)

    def parameter_problems(self, params) -> list[str]:
        """The problems of ``params`` (default: its ``problems()``)."""
        return params.problems()

    def prepare(self, params) -> None:
        """Derive what the model needs from valid ``params`` (a discretisation, a design)."""

    def configure(self) -> list[str]:
        """Rebuild the model parameters from the parameter variables; return the problems."""
        if self.params_class is None:
            return []
        params = self.make_params()
        problems = self.parameter_problems(params)
        if not problems and self.sample_period_valid():
            self._params = params
            self.prepare(params)
        return problems

    def restart(self) -> None:
        """Set the initial state."""

    def outputs(self) -> None:
        """Compute the outputs from the state and the inputs."""

    def advance(self, current_time: float, step_size: float) -> None:
        """Advance the state over one communication step."""

    def sample_period_valid(self) -> bool:
        """True if the FMU has no ``Ts`` or its ``Ts`` is valid (a slave may discretise for it)."""
        return "Ts" not in self._names or not sample_period_problems(self.Ts)

    # -- FMI plumbing -----------------------------------------------------------------

    def _fail(self, problems: list[str], prefix: str) -> None:
        """Log each problem with status error and raise :class:`ParameterError`.

        pythonfmu (0.6, 0.7) releases its references to the slave instance,
        its class and its log queue when a call raises, and releases them
        again when the instance is freed.  Each raise therefore first hands
        pythonfmu one extra reference to each of the three, kept for the life
        of the process, so the second release cannot free live objects (a
        use-after-free that otherwise crashes the importer's garbage
        collector after ``fmi2FreeInstance``).  The cost is one leaked
        instance per failed FMU.
        """
        for problem in problems:
            # pythonfmu hands the text to the importer's logger as its printf format: escape the '%'
            message = f"{self.instance_name}: {prefix}{problem}".replace("%", "%%")
            self.log(message, Fmi2Status.error)
        _RELEASED_BY_PYTHONFMU.append((type(self), self, self.log_queue))
        raise ParameterError(problems)

    def _apply_parameters(self) -> None:
        try:
            problems = self.configure()
        except ParameterError as error:  # raised by the model code, e.g. a discretisation that overflows
            problems = list(error.problems)
        if "Ts" in self._names:
            problems = sample_period_problems(self.Ts) + problems
        if problems:
            self._fail(problems, "invalid parameter: ")

    def enter_initialization_mode(self):
        self._initializing = True

    def _initial_outputs(self) -> None:
        """Outputs from the values set so far, for an importer reading them in initialisation mode."""
        try:
            valid = not self.configure() and self.sample_period_valid()
        except ParameterError:
            valid = False
        if valid:
            self.restart()
            self.outputs()

    def exit_initialization_mode(self):
        self._initializing = False
        self._apply_parameters()
        self.restart()
        self.outputs()
        self._live = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._stale:
            self.outputs()
        if self.interface.sampled:
            samples = samples_per_step(step_size, self.Ts)
            if samples is None:
                self._fail([step_size_problem(step_size, self.Ts)], "")
            for i in range(samples):
                if i:
                    self.outputs()
                self.advance(current_time + i * self.Ts, self.Ts)
        else:
            self.advance(current_time, step_size)
        self._now = current_time + step_size
        self._stale = True
        return True

    def _set(self, vrs, values) -> None:
        names, kinds = self._names, self._kinds
        parameters_changed = False
        for vr, value in zip(vrs, values):
            kind = kinds[vr]
            if self._live and self._fixed[vr]:
                self._fail([f"parameter {names[vr]} is fixed: it cannot change after initialisation"], "")
            if kind == "input" and isinstance(value, float) and not math.isfinite(value):
                self._fail([f"input {names[vr]} = {float(value)!r} is not finite"], "")
            setattr(self, names[vr], value)
            if kind == "parameter":
                parameters_changed = True
        if self._live:
            if parameters_changed:
                self._apply_parameters()
            self._stale = True

    def set_real(self, vrs, values):
        self._set(vrs, values)

    def set_integer(self, vrs, values):
        self._set(vrs, values)

    def set_boolean(self, vrs, values):
        self._set(vrs, [bool(v) for v in values])

    def set_string(self, vrs, values):
        self._set(vrs, values)

    def _refresh(self) -> None:
        """Bring the outputs up to date before a get; a non-finite output is an error, never a value."""
        if self._stale:
            self.outputs()
            self._stale = False
            bad = [(name, getattr(self, name)) for name in self._real_outputs
                   if not math.isfinite(getattr(self, name))]
            if bad:
                self._fail([f"output {name} = {float(value)!r} is not finite at t = {self._now!r}"
                            for name, value in bad], "")
        elif self._initializing:
            self._initial_outputs()

    def get_real(self, vrs):
        self._refresh()
        names = self._names
        return [getattr(self, names[vr]) for vr in vrs]

    def get_integer(self, vrs):
        self._refresh()
        names = self._names
        return [int(getattr(self, names[vr])) for vr in vrs]

    def get_boolean(self, vrs):
        self._refresh()
        names = self._names
        return [bool(getattr(self, names[vr])) for vr in vrs]

    def get_string(self, vrs):
        self._refresh()
        names = self._names
        return [str(getattr(self, names[vr])) for vr in vrs]


class LtiSlave(ModelSlave):
    """Base class of a slave whose model is one exactly discretised LTI block (the four linear FMUs).

    The concrete slave names ``params_class`` and ``discretize(params, dt)``
    (a :class:`~tcpa_fmi.models.lti.DiscreteStateSpace`); the block is
    discretised for the current communication step and again whenever the
    step changes, so it integrates exactly over any h with the input held.
    """

    discretize: ClassVar[Callable]
    """``discretize(params, dt)``: the block for a step ``dt`` [s] (a staticmethod)."""

    def prepare(self, params) -> None:
        self._system = self.discretize(params, getattr(self, "_dt", STEP_SIZE))

    def restart(self) -> None:
        self._x = self._system.zero_state()

    def step_block(self, step_size: float, u: float) -> None:
        """Advance the block over ``step_size`` [s] with the input ``u`` held."""
        if step_size != self._system.dt:
            self._dt = step_size
            self._system = self.discretize(self._params, step_size)
        self._x = self._system.step(self._x, u)
