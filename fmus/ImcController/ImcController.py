"""ImcController FMU: internal model control / feedforward of tcpa_fmi.controllers.imc."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.controllers import imc


class ImcController(Fmi2Slave):
    """e_M = y - G_D u, u_c = G_C (r - e_M), G_C = F G_D^-1, u = sat(u_c), v = sqrt(u) (eqs. 34-39)."""

    interface = interfaces.load("ImcController")
    params_class = imc.ImcParams

    def make_params(self):
        return self.parameters(imc.ImcParams, lam="lambda")

    def prepare(self, params):
        self._filters = imc.discretize(params, self.Ts)

    def restart(self):
        self._x = imc.initial_state(self._filters)

    def outputs(self):
        self._out = out = imc.imc_output(self._params, self._filters, self._x, self.r, self.y)
        self.e_M, self.u_c, self.u, self.v, self.y_desired = out

    def advance(self, current_time, step_size):
        self._x = imc.imc_update(self._params, self._filters, self._x, self._out, self.r)
