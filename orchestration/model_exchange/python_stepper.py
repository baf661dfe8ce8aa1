"""The step of a model-exchange component in the Python loop (:class:`PythonStepper`): ``me_step.c``'s
algorithm for rk4 and euler in the same floating-point order (the oracle for the C code), and CVODE through
FMPy's :class:`fmpy.sundials.CVodeSolver`."""

from __future__ import annotations

import ctypes
import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from tcpa_fmi.orchestration.model_exchange.calls import BISECTION_TOLERANCE, _real_inputs

if TYPE_CHECKING:
    from tcpa_fmi.orchestration.model_exchange import MeSlave

logger = logging.getLogger(__name__)


class _NoInput:
    """The ``input`` FMPy's CVodeSolver applies in its root function: the loop holds the inputs itself."""

    @staticmethod
    def apply(time, continuous=True, discrete=True, after_event=False):
        return None


class PythonStepper:
    """The step of an ME component in the Python loop: ``me_step.c``'s algorithm for rk4 and euler, and CVODE.

    ``do_step(component, t, h, no_set_state_prior)`` has the signature of ``fmi2DoStep`` and returns an
    fmi2Status.
    """

    def __init__(self, slave: MeSlave):
        self.slave = slave
        self.model, self.calls, self.c = slave.model, slave.calls, slave.model.component
        self.nx, self.nz = slave.nx, slave.nz
        self.method = slave.solver.method
        self.h_fixed = slave.solver.fixed_step(slave.step_size)
        self.x = np.zeros(max(self.nx, 1))
        self.z = np.zeros(max(self.nz, 1))
        self.z_new = np.zeros(max(self.nz, 1))
        self._dx = np.zeros(max(self.nx, 1))
        self._px = self._dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self.in_event_mode = self.pending = self.terminated = self.next_defined = 0
        self.next_time = self.time = 0.0
        self.cvode = None
        self._last_inputs: bytes | None = None
        self._info = None

    def due_events(self) -> int:
        """me_step.c's me_due_events."""
        if self.pending or self.in_event_mode or (self.next_defined and self.next_time <= self.time + 1e-9 * self.h_fixed):
            return self._event_iteration(self.time)
        return 0

    def set_real(self, component, vr, n, values) -> int:
        """me_step.c's me_set_real: the inputs set, then the events due at this point."""
        worst = self.calls.set_real(self.c, vr, n, values)
        if worst > 1 or self.terminated:
            return worst
        return max(worst, self.due_events())

    def restart(self) -> None:
        self.cvode = None
        self._last_inputs = None

    # -- the FMU's calls, statuses returned ----------------------------------------------------------------

    def _pointer(self, array: np.ndarray):
        return array.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def _derivatives(self, t: float, x: np.ndarray) -> tuple[int, np.ndarray]:
        worst = self.calls.set_time(self.c, t)
        if worst > 1:
            return worst, x
        status = self.calls.set_states(self.c, self._pointer(x), self.nx)
        worst = max(worst, status)
        if status > 1:
            return worst, x
        dx = np.empty(self.nx)
        status = self.calls.get_derivatives(self.c, self._pointer(dx), self.nx)
        return max(worst, status), dx

    def _method_step(self, t: float, x: np.ndarray, dt: float) -> tuple[int, np.ndarray]:
        """One step of the method from (t, x) over dt: the arithmetic of me_step.c's method_step."""
        if self.method == "euler":
            status, k1 = self._derivatives(t, x)
            return status, x + dt * k1
        half = 0.5 * dt
        s1, k1 = self._derivatives(t, x)
        if s1 > 1:
            return s1, x
        s2, k2 = self._derivatives(t + half, x + half * k1)
        if s2 > 1:
            return s2, x
        s3, k3 = self._derivatives(t + half, x + half * k2)
        if s3 > 1:
            return s3, x
        s4, k4 = self._derivatives(t + dt, x + dt * k3)
        if s4 > 1:
            return s4, x
        return max(s1, s2, s3, s4), x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def _set_point(self, t: float, x: np.ndarray) -> int:
        worst = self.calls.set_time(self.c, t)
        if worst <= 1 and self.nx:
            worst = max(worst, self.calls.set_states(self.c, self._pointer(x), self.nx))
        return worst

    def _indicators(self, z: np.ndarray) -> int:
        return self.calls.get_indicators(self.c, self._pointer(z), self.nz) if self.nz else 0

    def _event_at(self, t: float) -> int:
        """The event iteration at ``t``, then the event indicators after it (into ``z``); the worst status."""
        status = self._event_iteration(t)
        return status if status > 1 else max(status, self._indicators(self.z))

    def _event_iteration(self, t: float) -> int:
        from fmpy.fmi2 import fmi2EventInfo

        worst = self.calls.set_time(self.c, t)
        if worst > 1:
            return worst
        if not self.in_event_mode:
            worst = max(worst, self.calls.enter_event_mode(self.c))
            if worst > 1:
                return worst
            self.in_event_mode = 1
        info = fmi2EventInfo()
        info.newDiscreteStatesNeeded = 1
        while info.newDiscreteStatesNeeded:
            status = self.calls.new_discrete_states(self.c, info)
            worst = max(worst, status)
            if status > 1:
                return worst
            if info.terminateSimulation:
                self.terminated = 1
                return 2
        worst = max(worst, self.calls.enter_continuous_mode(self.c))
        self.in_event_mode = 0
        self.pending = 0
        self.next_defined = int(bool(info.nextEventTimeDefined))
        self.next_time = float(info.nextEventTime)
        if self.nx:
            worst = max(worst, self.calls.get_states(self.c, self._pointer(self.x), self.nx))
        if self.cvode is not None:
            self.cvode.reset(t)
        return worst

    def _completed(self) -> tuple[int, bool]:
        enter, terminate = ctypes.c_int(0), ctypes.c_int(0)
        status = self.calls.completed_step(self.c, 1, enter, terminate)
        if terminate.value:
            self.terminated = 1
            return 2, False
        return status, bool(enter.value)

    # -- the step ------------------------------------------------------------------------------------------

    def do_step(self, component, t: float, h: float, no_set_state_prior) -> int:
        if self.terminated:
            return 2
        t_end = t + h
        eps = 1e-9 * h
        worst = 0
        if self.pending or self.in_event_mode or (self.next_defined and self.next_time <= t + eps):
            worst = self._event_iteration(t)
            if worst > 1:
                return worst
        if self.nx:
            status = self.calls.get_states(self.c, self._pointer(self.x), self.nx)
            if status > 1:
                return status
        if self.method == "cvode":
            status = self._cvode_step(t, t_end, eps)
        else:
            status = self._fixed_steps(t, t_end, eps)
        return self._end_step(t_end, eps, max(worst, status))

    def _target(self, tc: float, t_end: float, eps: float) -> tuple[float, bool]:
        if self.next_defined and tc < self.next_time < t_end - eps:
            return self.next_time, True
        return t_end, False

    def _fixed_steps(self, t: float, t_end: float, eps: float) -> int:
        worst = self._indicators(self.z)
        if worst > 1:
            return worst
        tc, x = t, self.x.copy()
        while tc < t_end:
            target, time_event = self._target(tc, t_end, eps)
            if self.nx == 0 and self.nz == 0:
                status = self.calls.set_time(self.c, target)
                worst = max(worst, status)
                if status > 1:
                    return worst
                status, enter = self._completed()
                worst = max(worst, status)
                if status > 1:
                    return worst
                tc = target
                if time_event or enter:
                    status = self._event_iteration(tc)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                continue
            n = max(1, math.ceil((target - tc) / self.h_fixed - 1e-9))
            start, span = tc, target - tc
            state_event = False
            for i in range(1, n + 1):
                t1 = target if i == n else start + (i / n) * span
                status, x1 = self._method_step(tc, x, t1 - tc)
                worst = max(worst, status)
                if status > 1:
                    return worst
                status = self._set_point(t1, x1)
                worst = max(worst, status)
                if status > 1:
                    return worst
                status = self._indicators(self.z_new)
                worst = max(worst, status)
                if status > 1:
                    return worst
                if self.nz and np.any((self.z[:self.nz] > 0) != (self.z_new[:self.nz] > 0)):
                    status, t1, x1 = self._bisect(tc, x, t1, x1)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                    state_event = True
                status, enter = self._completed()
                worst = max(worst, status)
                if status > 1:
                    return worst
                tc, x = t1, x1
                if state_event or enter:
                    if state_event:
                        logger.info("%s: state event at t = %.12g s", self.slave.name, tc)
                    status = self._event_at(tc)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                    x = self.x.copy()
                    break
                self.z, self.z_new = self.z_new, self.z
            else:
                if time_event:
                    status = self._event_at(tc)
                    worst = max(worst, status)
                    if status > 1:
                        return worst
                    x = self.x.copy()
        self.x[:] = x
        return worst

    def _end_step(self, t_end: float, eps: float, worst: int) -> int:
        self.time = t_end
        if worst <= 1 and not self.slave.feedthrough and self.next_defined and self.next_time <= t_end + eps:
            worst = max(worst, self._event_iteration(t_end))
        return worst

    def _bisect(self, t0: float, x0: np.ndarray, t1: float, x1: np.ndarray) -> tuple[int, float, np.ndarray]:
        """The first time within BISECTION_TOLERANCE after the sign change of an indicator on (t0, t1], and the
        state there (one step of the method from (t0, x0)); the FMU left at that point."""
        a, b, xb, worst = t0, t1, x1, 0
        z_probe = np.zeros_like(self.z)
        while b - a > BISECTION_TOLERANCE:
            m = 0.5 * (a + b)
            status, xm = self._method_step(t0, x0, m - t0)
            worst = max(worst, status)
            if status > 1:
                return worst, b, xb
            status = max(self._set_point(m, xm), self._indicators(z_probe))
            worst = max(worst, status)
            if status > 1:
                return worst, b, xb
            if np.any((self.z[:self.nz] > 0) != (z_probe[:self.nz] > 0)):
                b, xb = m, xm
            else:
                a = m
        status = self._set_point(b, xb)
        return max(worst, status), b, xb

    def _cvode_step(self, t: float, t_end: float, eps: float) -> int:
        from fmpy.sundials import CVodeSolver

        model = self.model
        inputs = self._inputs_snapshot()
        if self.cvode is None:
            derivatives = model.getContinuousStateDerivatives if self.slave.fmi_version == 3 else model.getDerivatives
            self.cvode = CVodeSolver(nx=self.nx, nz=self.nz, get_x=model.getContinuousStates,
                                     set_x=model.setContinuousStates, get_dx=derivatives,
                                     get_z=model.getEventIndicators, get_nominals=model.getNominalsOfContinuousStates,
                                     set_time=model.setTime, input=_NoInput(), startTime=t,
                                     maxStep=self.slave.solver.step or self.slave.step_size,
                                     relativeTolerance=self.slave.solver.relative_tolerance, maxNumSteps=100000)
        elif inputs != self._last_inputs:
            self.cvode.reset(t)  # the held inputs jumped: the derivatives are discontinuous at t
        self._last_inputs = inputs
        worst, tc = 0, t
        try:
            while tc < t_end:
                target, time_event = self._target(tc, t_end, eps)
                state_event, _, tret = self.cvode.step(tc, target)
                model.setTime(tret)
                tc = target if not state_event else tret
                status, enter = self._completed()
                worst = max(worst, status)
                if status > 1:
                    return worst
                if state_event:
                    logger.info("%s: state event at t = %.12g s", self.slave.name, tc)
                if state_event or enter or (time_event and tc == target):
                    status = self._event_iteration(tc)  # resets CVODE at tc
                    worst = max(worst, status)
                    if status > 1:
                        return worst
        except Exception as exc:  # FMPy raises FMICallException / RuntimeError from CVODE's callbacks
            logger.error("%s: CVODE step from t = %g s failed: %s", self.slave.name, t, exc)
            return getattr(exc, "status", 3)
        return worst

    def _inputs_snapshot(self) -> bytes:
        """The values of the FMU's inputs now (a change means a jump of the held inputs at this point)."""
        inputs = _real_inputs(self.slave.description)
        if not inputs:
            return b""
        values = (ctypes.c_double * len(inputs))()
        self.calls.get_real(self.c, (ctypes.c_uint * len(inputs))(*inputs), len(inputs), values)
        return bytes(values)
