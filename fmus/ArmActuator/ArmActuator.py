"""ArmActuator FMU: the generated-force model of one arm TCPA of tcpa_fmi.models.arm."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, state
from tcpa_fmi.models import arm


class ArmActuator(Fmi2Slave):
    """tau_th f' + f = K_f v^2: first-order thermal lag from Joule power to generated force, stepped exactly."""

    description = "Generated force of one arm TCPA: first-order thermal lag from p = v^2 to the force f (eq. 56)"
    preset = ("ch4_3_arm", "actuator")
    stop_time = 120.0
    variables = (
        real_input("v", "V", "voltage applied to the TCPA"),
        real_output("f", "N", "generated force", depends_on=()),
        real_output("p", "V2", "squared voltage p = v^2 (Joule power times R)", depends_on=("v",)),
        parameter("K_f", "Real", "N/V2", "static generated force per squared volt"),
        parameter("tau_th", "Real", "s", "thermal time constant"),
    )
    continuous_states = (
        state("x1", "N", "model-exchange state of the observable canonical form of K_f/(tau_th s + 1): the force f"),
    )

    def configure(self):
        params = arm.ActuatorParams(K_f=self.K_f, tau_th=self.tau_th)
        problems = params.problems()
        if not problems:
            self._params = params
            self._system = arm.actuator_system(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = self._system.zero_state()

    def outputs(self):
        self.p = self.v * self.v
        self.f = self._system.output(self._x)

    def advance(self, current_time, step_size):
        if step_size != self._system.dt:
            self._dt = step_size
            self._system = arm.actuator_system(self._params, step_size)
        self._x = self._system.step(self._x, self.p)
