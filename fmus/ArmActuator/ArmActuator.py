"""ArmActuator FMU: the generated-force model of one arm TCPA of tcpa_fmi.models.arm."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import LtiSlave as Fmi2Slave
from tcpa_fmi.models import arm


class ArmActuator(Fmi2Slave):
    """tau_th f' + f = K_f v^2: first-order thermal lag from Joule power to generated force, stepped exactly."""

    interface = interfaces.load("ArmActuator")
    params_class = arm.ActuatorParams
    discretize = staticmethod(arm.actuator_system)

    def outputs(self):
        self.p = self.v * self.v
        self.f = self._system.output(self._x)

    def advance(self, current_time, step_size):
        self.step_block(step_size, self.p)
