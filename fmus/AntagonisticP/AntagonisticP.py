"""AntagonisticP FMU: the antagonistic P controller of tcpa_fmi.controllers.antagonistic_p."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, sample_period
from tcpa_fmi.controllers import antagonistic_p


class AntagonisticP(Fmi2Slave):
    """u = sat(Kp (r - y)), v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) (eq. 40)."""

    description = "Proportional control of the antagonistic TCPA with the split of eq. 40 (or one element only)"
    preset = ("ch4_2", "antagonistic_p")
    stop_time = 30.0
    variables = (
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v1", "V", "voltage of element 1 (contracts y)", depends_on=("r", "y")),
        real_output("v2", "V", "voltage of element 2 (extends y); 0 with antagonistic = false", depends_on=("r", "y")),
        real_output("u", "V", "saturated control signal u = v1 - v2", depends_on=("r", "y")),
        parameter("Kp", "Real", "V/%", "proportional gain"),
        parameter("v_max", "Real", "V", "voltage limit of each element (v_min = -v_max)"),
        parameter("antagonistic", "Boolean", "", "drive both elements; false = single actuator, v2 = 0"),
        sample_period(),
    )

    def configure(self):
        params = antagonistic_p.AntagonisticPParams(Kp=self.Kp, v_max=self.v_max, antagonistic=self.antagonistic)
        problems = params.problems()
        if not problems:
            self._params = params
        return problems

    def outputs(self):
        self.u, self.v1, self.v2 = antagonistic_p.antagonistic_p_output(self._params, self.r, self.y)
