"""TcpaPlant FMU: the Hammerstein TCPA model of tcpa_fmi.models.hammerstein."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.models import hammerstein


class TcpaPlant(Fmi2Slave):
    """y = G(s)[v^2 + d], stepped exactly with v and d held over each step."""

    interface = interfaces.load("TcpaPlant")

    def configure(self):
        params = hammerstein.HammersteinParams(
            order=self.order, a0=self.a0, a1=self.a1, a2=self.a2,
            b0=self.b0, b1=self.b1, b2=self.b2, y0=self.y0,
        )
        problems = params.problems()
        if not problems:
            self._params = params
            self._system = hammerstein.discretize(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = hammerstein.initial_state(self._params, self._system)

    def outputs(self):
        self.u = hammerstein.joule_input(self.v, self.d)
        self.y = self._system.output(self._x)

    def advance(self, current_time, step_size):
        if step_size != self._system.dt:
            self._dt = step_size
            self._system = hammerstein.discretize(self._params, step_size)
        self._x = self._system.step(self._x, self.u)
