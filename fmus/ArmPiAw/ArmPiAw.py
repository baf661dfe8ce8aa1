"""ArmPiAw FMU: PI with anti-windup of the robot arm angle, tcpa_fmi.controllers.arm_pi_aw."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.controllers import arm_pi_aw


class ArmPiAw(Fmi2Slave):
    """u_c = Kp e + Ki I, u = sat(u_c) in [-v_max, v_max] split onto v1, v2; z = e - (u_c - u)/Kp."""

    interface = interfaces.load("ArmPiAw")
    params_class = arm_pi_aw.ArmPiAwParams

    def parameter_problems(self, params):
        return params.problems(self.Ts)

    def restart(self):
        self.integral = 0.0

    def outputs(self):
        self._out = out = arm_pi_aw.arm_pi_aw_output(self._params, self.integral, self.r, self.theta)
        self.u_c, self.u, self.v1, self.v2 = out

    def advance(self, current_time, step_size):
        self.integral = arm_pi_aw.arm_pi_aw_update(self._params, self.integral, self._out, self.r, self.theta, step_size)
