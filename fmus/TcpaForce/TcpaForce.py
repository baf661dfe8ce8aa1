"""TcpaForce FMU: the generated-force model G_VF = G_VY/G_FY of tcpa_fmi.models.antagonistic."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.models import antagonistic


class TcpaForce(Fmi2Slave):
    """f = G_VF v with G_VF = G_VY / G_FY biproper (eqs. 41-43), stepped exactly with v held."""

    interface = interfaces.load("TcpaForce")

    def configure(self):
        params = antagonistic.ForceParams(
            b0_vy=self.b0_vy, a1_vy=self.a1_vy, a0_vy=self.a0_vy,
            b0_fy=self.b0_fy, a1_fy=self.a1_fy, a0_fy=self.a0_fy,
        )
        problems = params.problems()
        if not problems:
            self._params = params
            self._system = antagonistic.force_system(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = self._system.zero_state()

    def outputs(self):
        self.f = self._system.output(self._x, self.v)

    def advance(self, current_time, step_size):
        if step_size != self._system.dt:
            self._dt = step_size
            self._system = antagonistic.force_system(self._params, step_size)
        self._x = self._system.step(self._x, self.v)
