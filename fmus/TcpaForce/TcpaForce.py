"""TcpaForce FMU: the generated-force model G_VF = G_VY/G_FY of tcpa_fmi.models.antagonistic."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, state
from tcpa_fmi.models import antagonistic


class TcpaForce(Fmi2Slave):
    """f = G_VF v with G_VF = G_VY / G_FY biproper (eqs. 41-43), stepped exactly with v held."""

    description = "Generated force of one TCPA element: f = (G_VY/G_FY) v, biproper (direct feedthrough from v)"
    preset = ("ch4_2", "force")
    variables = (
        real_input("v", "V", "voltage applied to the TCPA element"),
        real_output("f", "N", "generated force f = G_VF v", depends_on=("v",)),
        parameter("b0_vy", "Real", "", "numerator of G_VY = b0_vy/(s^2 + a1_vy s + a0_vy) [%/(V.s2)] (eq. 42)"),
        parameter("a1_vy", "Real", "1/s", "coefficient of s in the denominator of G_VY (eq. 42)"),
        parameter("a0_vy", "Real", "", "coefficient of s^0 in the denominator of G_VY [1/s2] (eq. 42)"),
        parameter("b0_fy", "Real", "", "numerator of G_FY = b0_fy/(s^2 + a1_fy s + a0_fy) [%/(N.s2)] (eq. 41)"),
        parameter("a1_fy", "Real", "1/s", "coefficient of s in the denominator of G_FY (eq. 41)"),
        parameter("a0_fy", "Real", "", "coefficient of s^0 in the denominator of G_FY [1/s2] (eq. 41)"),
    )
    continuous_states = (
        state("x1", "N", "model-exchange state 1 of the observable canonical form of G_VF: f = x1 + D v"),
        state("x2", "", "model-exchange state 2 of the observable canonical form of G_VF"),
    )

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
