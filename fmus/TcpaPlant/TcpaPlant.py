"""TcpaPlant FMU: the Hammerstein TCPA model of tcpa_fmi.models.hammerstein."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import LtiSlave as Fmi2Slave
from tcpa_fmi.models import hammerstein


class TcpaPlant(Fmi2Slave):
    """y = G(s)[v^2 + d], stepped exactly with v and d held over each step."""

    interface = interfaces.load("TcpaPlant")
    params_class = hammerstein.HammersteinParams
    discretize = staticmethod(hammerstein.discretize)

    def restart(self):
        self._x = hammerstein.initial_state(self._params, self._system)

    def outputs(self):
        self.u = hammerstein.joule_input(self.v, self.d)
        self.y = self._system.output(self._x)

    def advance(self, current_time, step_size):
        self.step_block(step_size, self.u)
