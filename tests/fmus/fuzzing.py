"""Fuzzing of one FMU through FMPy's FMI 2.0 co-simulation API (support for tests and benchmarks/fuzz_fmus.py).

Two properties, for either flavor:

- random inputs across and beyond the physical range (0, negative voltages, 1e6): no crash and no
  non-finite output while the inputs are finite (an output that would overflow is an error status with a
  logged message instead); a non-finite input is refused with an error status and a message naming it;
- each parameter set alone to NaN, +/-inf, 0, negative and huge: either the FMU accepts it and then runs
  with finite outputs, or fmi2ExitInitializationMode fails with a logged message naming the parameter.
"""

from __future__ import annotations

import math
import random
import shutil
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

from tcpa_fmi.fmu import interfaces

HUGE = 1e12
"""The 'huge' parameter value: far beyond any physical value, still representable after a few products."""

PARAMETER_VALUES = {
    "Real": (math.nan, math.inf, -math.inf, 0.0, -1.0, HUGE),
    "Integer": (0, -1, 10**9),
    "String": ("", "bogus"),
}
"""Values each parameter is set to, one at a time (Booleans have no invalid value)."""

SPECIAL_INPUTS = (0.0, -10.0, 1e6, -1e6, 1e-300)


@dataclass
class Outcome:
    """What one fuzz run did."""

    accepted: bool = True
    """The FMU initialised (parameter cases) / the run completed."""
    messages: list[str] = field(default_factory=list)
    """Every message the FMU logged."""
    steps: int = 0
    """Communication steps done."""
    problem: str | None = None
    """A violated property (None: the run was fine)."""


class FuzzedFmu:
    """One extracted FMU that can be instantiated many times with a recording logger."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(path))
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input" and v.type == "Real"]
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.parameters = [v for v in self.md.modelVariables if v.causality == "parameter"]
        self.sampled = interfaces.load(self.md.coSimulation.modelIdentifier).sampled
        """A discrete block: its communication steps must be whole multiples of its ``Ts``."""

    def close(self) -> None:
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def _instance(self, outcome: Outcome, name: str):
        def log(component, instance_name, status, category, message):
            outcome.messages.append(message.decode("utf-8", "replace"))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate(callbacks=callbacks, loggingOn=True)
        fmu._fuzz_callbacks = callbacks  # keep the callbacks alive as long as the instance
        fmu.setupExperiment(startTime=0.0)
        return fmu

    def _set(self, fmu, var, value) -> None:
        setter = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean,
                  "String": fmu.setString}[var.type]
        setter([var.valueReference], [value])

    def _step_checked(self, fmu, outcome: Outcome, values: dict[str, float], t: float, h: float = 0.001) -> bool:
        """Set finite inputs, read outputs, step; False (with outcome.problem set if it is one) on an error."""
        try:
            for var in self.inputs:
                if var.name in values:
                    self._set(fmu, var, values[var.name])
            outs = fmu.getReal([v.valueReference for v in self.outputs]) if self.outputs else []
            for var, value in zip(self.outputs, outs):
                if not math.isfinite(value):
                    outcome.problem = f"output {var.name} = {value!r} returned with status OK at t = {t}"
                    return False
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        except FMICallException:
            if not outcome.messages:
                outcome.problem = f"error status without a logged message at t = {t}"
            outcome.accepted = False
            return False
        outcome.steps += 1
        return True

    def fuzz_inputs(self, steps: int, seed: int, ranges: dict[str, tuple[float, float]]) -> Outcome:
        """``steps`` steps of random inputs (held 1-50 steps; within 2x the range, and special values)."""
        rng = random.Random(seed)
        outcome = Outcome()
        fmu = self._instance(outcome, "fuzz")
        try:
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            values: dict[str, float] = {}
            hold = 0
            for k in range(steps):
                if hold == 0:
                    hold = rng.randint(1, 50)
                    for var in self.inputs:
                        lo, hi = ranges.get(var.name, (0.0, 1.0))
                        span = max(abs(lo), abs(hi), 1.0)
                        values[var.name] = (rng.choice(SPECIAL_INPUTS) if rng.random() < 0.1
                                            else rng.uniform(-2.0 * span, 2.0 * span))
                hold -= 1
                if not self._step_checked(fmu, outcome, values, k * 0.001):
                    break
        finally:
            fmu.freeInstance()
        return outcome

    def non_finite_input(self, var_name: str, value: float) -> Outcome:
        """Set one input to a non-finite value after initialisation: must be refused with a message."""
        outcome = Outcome()
        fmu = self._instance(outcome, "fuzz")
        try:
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            try:
                self._set(fmu, self.vars[var_name], value)
                outcome.problem = f"input {var_name} = {value!r} accepted"
            except FMICallException:
                outcome.accepted = False
                if not any(var_name in m for m in outcome.messages):
                    outcome.problem = f"input {var_name} = {value!r} refused without naming it: {outcome.messages}"
        finally:
            fmu.freeInstance()
        return outcome

    def fuzz_parameter(self, var_name: str, value, steps: int, inputs: dict[str, float]) -> Outcome:
        """Initialise with one parameter set to ``value``, then run ``steps`` steps with ``inputs`` held."""
        outcome = Outcome()
        fmu = self._instance(outcome, "fuzz")
        try:
            fmu.enterInitializationMode()
            try:
                self._set(fmu, self.vars[var_name], value)
                fmu.exitInitializationMode()
            except FMICallException:
                outcome.accepted = False
                if not any(var_name in m for m in outcome.messages):
                    outcome.problem = f"{var_name} = {value!r} refused without naming it: {outcome.messages}"
                return outcome
            # a discrete block given another sample period is stepped at it (1 ms is no multiple of 1e12 s)
            h = float(value) if var_name == "Ts" and self.sampled else 0.001
            for k in range(steps):
                if not self._step_checked(fmu, outcome, inputs, k * h, h):
                    if outcome.problem is None:
                        outcome.problem = f"{var_name} = {value!r} accepted, then the run failed: {outcome.messages}"
                    break
        finally:
            fmu.freeInstance()
        return outcome


def input_ranges(source: Path) -> tuple[dict[str, tuple[float, float]], dict[str, float]]:
    """Per input: (min, max) of the FMU's Cross-Check inputs, and a typical value (their maximum)."""
    from fmpy.util import read_csv

    path = source / f"{source.name}_in.csv"
    if not path.is_file():
        return {}, {}
    data = read_csv(str(path))
    ranges = {n: (float(data[n].min()), float(data[n].max())) for n in data.dtype.names[1:]}
    return ranges, {n: hi for n, (lo, hi) in ranges.items()}
