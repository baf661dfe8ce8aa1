"""TcpaForce FMU: the generated-force model G_VF = G_VY/G_FY of tcpa_fmi.models.antagonistic."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import LtiSlave as Fmi2Slave
from tcpa_fmi.models import antagonistic


class TcpaForce(Fmi2Slave):
    """f = G_VF v with G_VF = G_VY / G_FY biproper (eqs. 41-43), stepped exactly with v held."""

    interface = interfaces.load("TcpaForce")
    params_class = antagonistic.ForceParams
    discretize = staticmethod(antagonistic.force_system)

    def outputs(self):
        self.f = self._system.output(self._x, self.v)

    def advance(self, current_time, step_size):
        self.step_block(step_size, self.v)
