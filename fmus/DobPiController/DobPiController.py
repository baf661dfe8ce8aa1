"""DobPiController FMU: PI + disturbance observer of tcpa_fmi.controllers.dob."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.controllers import dob


class DobPiController(Fmi2Slave):
    """u_c = u_FB - d_hat, d_hat = Q G^-1 y - Q u, u = sat(u_c), v = sqrt(u) (eqs. 20-28, 30)."""

    interface = interfaces.load("DobPiController")
    params_class = dob.DobParams

    def parameter_problems(self, params):
        return params.problems(self.Ts)

    def prepare(self, params):
        self._filters = dob.discretize(params, self.Ts)

    def restart(self):
        self._x = dob.initial_state(self._filters)

    def outputs(self):
        self._out = out = dob.dob_output(self._params, self._filters, self._x, self.r, self.y)
        self.u_fb, self.d_hat, self.u_c, self.u, self.v = out
        self.integral = self._x.integral

    def advance(self, current_time, step_size):
        self._x = dob.dob_update(self._params, self._filters, self._x, self._out, self.r, self.y, step_size)
