"""PiController FMU: PI and PI with anti-windup of tcpa_fmi.controllers.pi."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import Variable, parameter, real_input, real_output, sample_period
from tcpa_fmi.controllers import pi


class PiController(Fmi2Slave):
    """u_c = Kp e + Ki I, u = sat(u_c), v = sqrt(u); anti-windup z = e - (u_c - u)/Kp (eqs. 13-16)."""

    description = "Discrete PI controller with optional anti-windup (eq. 16) and inverse Joule compensator v = sqrt(u)"
    preset = ("ch3_2", "pi")
    variables = (
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v", "V", "voltage to apply: sqrt(u) with the compensator, else u", depends_on=("r", "y")),
        real_output("u", "V2", "saturated control signal", depends_on=("r", "y")),
        real_output("u_c", "V2", "computed control signal before saturation", depends_on=("r", "y")),
        Variable("integral", "local", "Real", "%.s", "integrator state I of the error"),
        parameter("Kp", "Real", "V2/%", "proportional gain"),
        parameter("Ki", "Real", "V2/(%.s)", "integral gain"),
        parameter("u_min", "Real", "V2", "lower saturation limit of u"),
        parameter("u_max", "Real", "V2", "upper saturation limit of u"),
        parameter("anti_windup", "Boolean", "", "use the anti-windup feedback of eq. 16"),
        parameter("sqrt_compensation", "Boolean", "", "output v = sqrt(u) (eq. 13) instead of v = u"),
        sample_period(),
    )

    def configure(self):
        params = pi.PiParams(
            Kp=self.Kp, Ki=self.Ki, u_min=self.u_min, u_max=self.u_max,
            anti_windup=self.anti_windup, sqrt_compensation=self.sqrt_compensation,
        )
        problems = params.problems(self.Ts)
        if not problems:
            self._params = params
        return problems

    def restart(self):
        self.integral = 0.0

    def outputs(self):
        self._out = out = pi.pi_output(self._params, self.integral, self.r, self.y)
        self.u_c, self.u, self.v = out

    def advance(self, current_time, step_size):
        self.integral = pi.pi_update(self._params, self.integral, self._out, self.r, self.y, step_size)
