"""ArmActuator FMU: the generated-force model of one arm TCPA of tcpa_fmi.models.arm."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.models import arm


class ArmActuator(Fmi2Slave):
    """tau_th f' + f = K_f v^2: first-order thermal lag from Joule power to generated force, stepped exactly."""

    interface = interfaces.load("ArmActuator")

    def configure(self):
        params = arm.ActuatorParams(K_f=self.K_f, tau_th=self.tau_th)
        problems = params.problems()
        if not problems:
            self._params = params
            self._system = arm.actuator_system(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = self._system.zero_state()

    def outputs(self):
        self.p = self.v * self.v
        self.f = self._system.output(self._x)

    def advance(self, current_time, step_size):
        if step_size != self._system.dt:
            self._dt = step_size
            self._system = arm.actuator_system(self._params, step_size)
        self._x = self._system.step(self._x, self.p)
