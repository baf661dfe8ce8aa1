"""PiController FMU: PI and PI with anti-windup of tcpa_fmi.controllers.pi."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.controllers import pi


class PiController(Fmi2Slave):
    """u_c = Kp e + Ki I, u = sat(u_c), v = sqrt(u); anti-windup z = e - (u_c - u)/Kp (eqs. 13-16)."""

    interface = interfaces.load("PiController")
    params_class = pi.PiParams

    def parameter_problems(self, params):
        return params.problems(self.Ts)

    def restart(self):
        self.integral = 0.0

    def outputs(self):
        self._out = out = pi.pi_output(self._params, self.integral, self.r, self.y)
        self.u_c, self.u, self.v = out

    def advance(self, current_time, step_size):
        self.integral = pi.pi_update(self._params, self.integral, self._out, self.r, self.y, step_size)
