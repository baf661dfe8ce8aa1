"""ArmPiAw FMU: PI with anti-windup of the robot arm angle, tcpa_fmi.controllers.arm_pi_aw."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import Variable, parameter, real_input, real_output, sample_period
from tcpa_fmi.controllers import arm_pi_aw


class ArmPiAw(Fmi2Slave):
    """u_c = Kp e + Ki I, u = sat(u_c) in [-v_max, v_max] split onto v1, v2; z = e - (u_c - u)/Kp."""

    description = "PI control with anti-windup (eq. 16) of the robot-arm angle, output split onto two TCPAs (eq. 40)"
    preset = ("ch4_3_arm", "arm_pi_aw")
    stop_time = 120.0
    variables = (
        real_input("r", "rad", "reference link angle"),
        real_input("theta", "rad", "measured link angle"),
        real_output("v1", "V", "voltage of actuator 1 (positive torque)", depends_on=("r", "theta")),
        real_output("v2", "V", "voltage of actuator 2 (negative torque)", depends_on=("r", "theta")),
        real_output("u", "V", "saturated control signal u = v1 - v2", depends_on=("r", "theta")),
        real_output("u_c", "V", "computed control signal before saturation", depends_on=("r", "theta")),
        Variable("integral", "local", "Real", "rad.s", "integrator state I of the angle error"),
        parameter("Kp", "Real", "V/rad", "proportional gain"),
        parameter("Ki", "Real", "V/(rad.s)", "integral gain"),
        parameter("v_max", "Real", "V", "voltage limit of each actuator (u in [-v_max, v_max])"),
        parameter("anti_windup", "Boolean", "", "use the anti-windup feedback of eq. 16"),
        sample_period(),
    )

    def configure(self):
        params = arm_pi_aw.ArmPiAwParams(Kp=self.Kp, Ki=self.Ki, v_max=self.v_max, anti_windup=self.anti_windup)
        problems = params.problems(self.Ts)
        if not problems:
            self._params = params
        return problems

    def restart(self):
        self.integral = 0.0

    def outputs(self):
        self._out = out = arm_pi_aw.arm_pi_aw_output(self._params, self.integral, self.r, self.theta)
        self.u_c, self.u, self.v1, self.v2 = out

    def advance(self, current_time, step_size):
        self.integral = arm_pi_aw.arm_pi_aw_update(self._params, self.integral, self._out, self.r, self.theta, step_size)
