"""AntagonisticP FMU: the antagonistic P controller of tcpa_fmi.controllers.antagonistic_p."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.controllers import antagonistic_p


class AntagonisticP(Fmi2Slave):
    """u = sat(Kp (r - y)), v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) (eq. 40)."""

    interface = interfaces.load("AntagonisticP")
    params_class = antagonistic_p.AntagonisticPParams

    def outputs(self):
        self.u, self.v1, self.v2 = antagonistic_p.antagonistic_p_output(self._params, self.r, self.y)
