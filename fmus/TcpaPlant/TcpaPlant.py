"""TcpaPlant FMU: the Hammerstein TCPA model of tcpa_fmi.models.hammerstein."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, state
from tcpa_fmi.models import hammerstein


class TcpaPlant(Fmi2Slave):
    """y = G(s)[v^2 + d], stepped exactly with v and d held over each step."""

    description = "Hammerstein TCPA model: displacement y = G(s)[v^2 + d], G strictly proper of order 1..3"
    preset = ("ch3_2", "plant")
    variables = (
        real_input("v", "V", "voltage applied to the TCPA"),
        real_input("d", "V2", "input disturbance added to u = v^2"),
        real_output("y", "%", "displacement (contraction strain of the 100 mm actuator)", depends_on=()),
        real_output("u", "V2", "squared-voltage input u = v^2 + d", depends_on=("v", "d")),
        parameter("order", "Integer", "", "order n of G(s), 1..3", tunable=False),
        parameter("a0", "Real", "", "denominator coefficient of s^0 of G(s)"),
        parameter("a1", "Real", "", "denominator coefficient of s^1 of G(s) (orders 2, 3)"),
        parameter("a2", "Real", "", "denominator coefficient of s^2 of G(s) (order 3)"),
        parameter("b0", "Real", "", "numerator coefficient of s^0 of G(s)"),
        parameter("b1", "Real", "", "numerator coefficient of s^1 of G(s) (orders 2, 3)"),
        parameter("b2", "Real", "", "numerator coefficient of s^2 of G(s) (order 3)"),
        parameter("y0", "Real", "%", "initial displacement (model starts at rest at this equilibrium)", tunable=False),
    )
    continuous_states = (
        state("x1", "%", "model-exchange state 1 of the observable canonical form of G(s): the displacement y"),
        state("x2", "", "model-exchange state 2 of the observable canonical form (orders 2, 3; else 0)"),
        state("x3", "", "model-exchange state 3 of the observable canonical form (order 3; else 0)"),
    )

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
