"""Drive one FMU step by step through FMPy's FMU2Slave API (test support)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ctypes import byref

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy


class FmuStepper:
    """Instantiate an FMU, set start values, and step it with given inputs.

    Parameters
    ----------
    path : Path
        The ``.fmu`` file.
    start_values : dict, optional
        Parameter name -> value, set before initialisation.
    instance_name : str
    """

    def __init__(self, path: Path, start_values: dict[str, Any] | None = None, instance_name: str = "test"):
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.set(start_values or {})
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def set(self, values: dict[str, Any]) -> None:
        """Set variables by name with the setter of their type."""
        for name, value in values.items():
            var = self.vars[name]
            setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                      "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[var.type]
            setter([var.valueReference], [value])

    def get(self, *names: str) -> list[float]:
        """Real values by name."""
        return self.fmu.getReal([self.vars[n].valueReference for n in names])

    def step(self, h: float = 0.001) -> None:
        """One communication step from the current time."""
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


class LoggedFmu:
    """Instantiate an FMU with a logger that records its messages, up to setupExperiment (rejection tests)."""

    def __init__(self, path: Path, instance_name: str = "bad"):
        self.messages: list[str] = []
        md = read_model_description(str(path))
        self.vars = {v.name: v for v in md.modelVariables}
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
        self._callbacks = callbacks
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)

    def _log(self, component, instance_name, status, category, message):
        self.messages.append(message.decode("utf-8"))

    def set(self, name: str, value) -> None:
        """Set a Real, Integer or Boolean variable by name."""
        var = self.vars[name]
        setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger, "Boolean": self.fmu.setBoolean}[var.type]
        setter([var.valueReference], [value])
