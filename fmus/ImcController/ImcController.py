"""ImcController FMU: internal model control / feedforward of tcpa_fmi.controllers.imc."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, sample_period
from tcpa_fmi.controllers import imc


class ImcController(Fmi2Slave):
    """e_M = y - G_D u, u_c = G_C (r - e_M), G_C = F G_D^-1, u = sat(u_c), v = sqrt(u) (eqs. 34-39)."""

    description = (
        "Internal model control: G_D = b0/(s^3 + a2 s^2 + a1 s + a0), F = 1/(lambda s + 1)^3, "
        "G_C = F/G_D, e_M = y - G_D u, u_c = G_C (r - e_M); feedforward = true cuts e_M (u_c = G_C r)"
    )
    preset = ("ch3_4", "imc")
    variables = (
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v", "V", "voltage to apply, sqrt(u)", depends_on=("r", "y")),
        real_output("u", "V2", "saturated control signal", depends_on=("r", "y")),
        real_output("u_c", "V2", "computed control signal G_C (r - e_M) before saturation", depends_on=("r", "y")),
        real_output("e_M", "%", "model error y - G_D u (0 with feedforward = true)", depends_on=("y",)),
        real_output("y_desired", "%", "desired displacement: r through the discrete cascade G_D G_C (= F r up to "
                    "the 1 ms sampling)", depends_on=()),
        parameter("lambda", "Real", "s", "time constant of the reference model F = 1/(lambda s + 1)^3"),
        parameter("a0", "Real", "1/s3", "model denominator coefficient of s^0"),
        parameter("a1", "Real", "1/s2", "model denominator coefficient of s^1"),
        parameter("a2", "Real", "1/s", "model denominator coefficient of s^2"),
        parameter("b0", "Real", "%/(V2.s3)", "model numerator G_D = b0/(s^3 + a2 s^2 + a1 s + a0)"),
        parameter("u_min", "Real", "V2", "lower saturation limit of u"),
        parameter("u_max", "Real", "V2", "upper saturation limit of u"),
        parameter("feedforward", "Boolean", "", "cut the feedback path: e_M = 0, u_c = G_C r (SPEC 2.4)"),
        sample_period(),
    )

    def configure(self):
        params = imc.ImcParams(
            lam=getattr(self, "lambda"), a0=self.a0, a1=self.a1, a2=self.a2, b0=self.b0,
            u_min=self.u_min, u_max=self.u_max, feedforward=self.feedforward,
        )
        problems = params.problems()
        if not problems:
            self._params = params
            self._filters = imc.discretize(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = imc.initial_state(self._filters)

    def outputs(self):
        self._out = out = imc.imc_output(self._params, self._filters, self._x, self.r, self.y)
        self.e_M, self.u_c, self.u, self.v, self.y_desired = out

    def advance(self, current_time, step_size):
        if step_size != self._filters.g_d.dt:
            self._dt = step_size
            self._filters = imc.discretize(self._params, step_size)
        self._x = imc.imc_update(self._params, self._filters, self._x, self._out, self.r)
