"""The error state of the native runtime (FMI 2.0 section 2.1.5, FMI 3.0's state machine), CS and ME,
FMI 2.0 and 3.0, through FMPy's low-level FMU2Slave/FMU2Model/FMU3Slave/FMU3Model classes.

Any call that returns fmi2Error/fmi3Error puts the instance into the error state: the next step (or
any call the standard does not allow there) is refused with "<instance>: <function>: instance is in the
error state after: <first error>"; the getters still answer; reset, or restoring an FMU state saved
before the error, brings it back, and it then runs as a clean instance does.
"""

from __future__ import annotations

from ctypes import POINTER, byref

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real)
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3Float64
from fmpy.logging import addLoggerProxy

from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
from tcpa_fmi.fmu.native_build import FMI3_PLATFORMS, build_native_fmu
from tests.conftest import REPO, shared_folder

UNSTABLE = {"a0": -1e4}     # TcpaPlant with a real pole near s = +3.9 1/s: y overflows after ~180 s
H = 1.0                     # CS step [s]: TcpaPlant is continuous, exact over any h


def _build_fmi3(out):
    source = REPO / "fmus" / "TcpaPlant"
    slave = load_slave_class(source)
    build_native_fmu(source, out, slave, resolve_parameters(slave), platforms=FMI3_PLATFORMS[:1], fmi_version=3)


@pytest.fixture(scope="module")
def plant(native_fmu_dir, tmp_path_factory):
    """TcpaPlant.fmu per FMI version."""
    return {2: native_fmu_dir / "TcpaPlant.fmu",
            3: shared_folder(tmp_path_factory, "error_state_fmi3", _build_fmi3) / "TcpaPlant.fmu"}


class Plant:
    """One TcpaPlant instance, FMI 2.0 or 3.0, CS or ME, its messages recorded."""

    def __init__(self, path, version, me, name="plant"):
        self.version, self.me, self.messages = version, me, []
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.nx = md.numberOfContinuousStates
        kind = md.modelExchange if me else md.coSimulation
        if version == 2:
            cls = FMU2Model if me else FMU2Slave
            self.fmu = cls(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=kind.modelIdentifier,
                           instanceName=name)
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(lambda c, n, s, cat, m: self.messages.append(m.decode()))
            callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            addLoggerProxy(byref(callbacks))
            self._callbacks = callbacks
            self.fmu.instantiate(callbacks=callbacks, loggingOn=False)
        else:
            cls = FMU3Model if me else FMU3Slave
            self.fmu = cls(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=kind.modelIdentifier,
                           instanceName=name)
            self.fmu.instantiate(loggingOn=False, logMessage=lambda e, s, c, m: self.messages.append(m.decode()))
        self.name = name

    def function(self, name):
        """The FMI function name of a call in this version ("DoStep" -> "fmi2DoStep")."""
        return f"fmi{self.version}{name}"

    def set(self, values):
        for name, value in values.items():
            integer = self.types[name] in ("Integer", "Int32")
            if self.version == 2:
                (self.fmu.setInteger if integer else self.fmu.setReal)([self.vr[name]], [value])
            else:
                (self.fmu.setInt32 if integer else self.fmu.setFloat64)([self.vr[name]], [value])

    def get(self, *names):
        get = self.fmu.getReal if self.version == 2 else self.fmu.getFloat64
        return get([self.vr[n] for n in names])

    def initialise(self, values):
        if self.version == 2:
            self.fmu.setupExperiment(startTime=0.0)
        self.set(values)
        if self.version == 2:
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        if self.me:
            self.events()
            self.fmu.enterContinuousTimeMode()

    def events(self):
        self.fmu.newDiscreteStates() if self.version == 2 else self.fmu.updateDiscreteStates()

    def reset(self):
        self.fmu.reset()

    # co-simulation
    def step(self, t):
        self.fmu.doStep(t, H)

    # model exchange: explicit Euler over the FMU's derivatives
    def states(self):
        x = np.zeros(self.nx)
        self.fmu.getContinuousStates(x.ctypes.data_as(POINTER(fmi2Real if self.version == 2 else fmi3Float64)),
                                     self.nx)
        return x

    def set_states(self, x):
        x = np.ascontiguousarray(x, dtype=float)
        self.fmu.setContinuousStates(x.ctypes.data_as(POINTER(fmi2Real if self.version == 2 else fmi3Float64)),
                                     self.nx)

    def euler(self, t, h=1e-3):
        self.fmu.setTime(t)
        dx = np.zeros(self.nx)
        pointer = dx.ctypes.data_as(POINTER(fmi2Real if self.version == 2 else fmi3Float64))
        if self.version == 2:
            self.fmu.getDerivatives(pointer, self.nx)
        else:
            self.fmu.getContinuousStateDerivatives(pointer, self.nx)
        self.set_states(self.states() + h * dx)
        self.fmu.completedIntegratorStep()

    def save(self):
        return self.fmu.getFMUstate() if self.version == 2 else self.fmu.getFMUState()

    def restore(self, state):
        if self.version == 2:
            self.fmu.setFMUstate(state)
            self.fmu.freeFMUstate(state)
        else:
            self.fmu.setFMUState(state)
            self.fmu.freeFMUState(state)

    def refused(self, call, function):
        """call fails, logging the error-state message with the first error."""
        with pytest.raises(FMICallException):
            call()
        assert self.messages[-1] == (f"{self.name}: {self.function(function)}: instance is in the error state "
                                     f"after: {self.first_error}")

    def close(self):
        self.fmu.freeInstance()


def clean_cs_run(path, version, values, steps):
    plant = Plant(path, version, me=False, name="clean")
    try:
        plant.initialise({"v": 1.0, **values})
        for k in range(steps):
            plant.step(k * H)
        return plant.get("y", "x1", "x2", "x3")
    finally:
        plant.close()


def clean_me_run(path, version, steps):
    plant = Plant(path, version, me=True, name="clean")
    try:
        plant.initialise({"v": 1.0})
        for k in range(steps):
            plant.euler(k * 1e-3)
        return plant.get("y", "x1", "x2", "x3")
    finally:
        plant.close()


@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_cs_error_refuses_the_next_step_and_reset_or_a_saved_state_recovers(plant, version):
    path = plant[version]
    after_20 = clean_cs_run(path, version, UNSTABLE, 20)
    clean = clean_cs_run(path, version, {}, 10)
    fmu = Plant(path, version, me=False)
    try:
        fmu.initialise({"v": 1.0, **UNSTABLE})
        for k in range(10):
            fmu.step(k * H)
        saved = fmu.save()
        k = 10
        with pytest.raises(FMICallException):  # y overflows: "output y = inf is not finite"
            while k < 1000:
                fmu.step(k * H)
                k += 1
        fmu.first_error = fmu.messages[-1]
        assert fmu.first_error.startswith("plant: output y = ") and "is not finite" in fmu.first_error
        fmu.refused(lambda: fmu.step(k * H), "DoStep")
        fmu.refused(lambda: fmu.set({"v": 2.0}), "SetReal" if version == 2 else "SetFloat64")
        fmu.refused(fmu.fmu.terminate, "Terminate")
        fmu.get("y", "x1")  # the getters answer (values for debugging)
        fmu.restore(saved)  # the state of t = 10 s, before the error
        for j in range(10, 20):
            fmu.step(j * H)
        assert fmu.get("y", "x1", "x2", "x3") == after_20
        fmu.reset()
        fmu.initialise({"v": 1.0})  # start values again: the stable preset
        for j in range(10):
            fmu.step(j * H)
        assert fmu.get("y", "x1", "x2", "x3") == clean
    finally:
        fmu.close()


@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_me_error_refuses_the_next_call_and_reset_or_a_saved_state_recovers(plant, version):
    path = plant[version]
    clean = clean_me_run(path, version, 20)
    fmu = Plant(path, version, me=True)
    try:
        # an invalid parameter at the exit of initialisation is an error like any other
        fmu.set({"order": 7})
        fmu.fmu.enterInitializationMode() if version == 2 else fmu.fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException):
            fmu.fmu.exitInitializationMode()
        fmu.first_error = fmu.messages[-1]
        assert fmu.first_error == "plant: invalid parameter: order = 7 must be 1, 2 or 3"
        fmu.refused(fmu.fmu.exitInitializationMode, "ExitInitializationMode")
        fmu.refused(fmu.fmu.enterContinuousTimeMode, "EnterContinuousTimeMode")
        fmu.reset()
        fmu.initialise({"v": 1.0})
        for k in range(10):
            fmu.euler(k * 1e-3)
        saved = fmu.save()
        with pytest.raises(FMICallException):
            fmu.set_states([np.nan, 0.0, 0.0])
        fmu.first_error = fmu.messages[-1]
        assert fmu.first_error == "plant: continuous state 0 = nan is not finite"
        fmu.refused(lambda: fmu.fmu.setTime(0.5), "SetTime")
        fmu.states()  # a getter
        fmu.restore(saved)
        for k in range(10, 20):
            fmu.euler(k * 1e-3)
        assert fmu.get("y", "x1", "x2", "x3") == clean
    finally:
        fmu.close()
