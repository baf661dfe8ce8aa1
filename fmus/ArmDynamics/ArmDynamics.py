"""ArmDynamics FMU: the one-link arm with both actuators' mechanics of tcpa_fmi.models.arm."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.models import arm


class ArmDynamics(Fmi2Slave):
    """J_eq theta'' + c_eq theta' + k_eq theta + m g l sin(theta) = r_p (f1 - f2), RK4 with f1, f2 held."""

    interface = interfaces.load("ArmDynamics")
    params_class = arm.ArmParams

    def restart(self):
        self._state = arm.initial_state(self._params)

    def outputs(self):
        self.theta, self.omega = self._state
        self.y1, self.y2 = arm.displacements(self._params, self.theta)

    def advance(self, current_time, step_size):
        self._state = arm.arm_step(self._params, self._state, self.f1, self.f2, step_size)
