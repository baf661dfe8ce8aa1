"""DobPiController FMU: PI + disturbance observer of tcpa_fmi.controllers.dob."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import Variable, parameter, real_input, real_output, sample_period
from tcpa_fmi.controllers import dob


class DobPiController(Fmi2Slave):
    """u_c = u_FB - d_hat, d_hat = Q G^-1 y - Q u, u = sat(u_c), v = sqrt(u) (eqs. 20-28, 30)."""

    description = (
        "PI controller with a disturbance observer: nominal G = b/(s + a), Q = 1/(Tc s + 1), "
        "d_hat = Q G^-1 y - Q u, u_c = u_FB - d_hat, v = sqrt(sat(u_c))"
    )
    preset = ("ch3_3", "dob")
    variables = (
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v", "V", "voltage to apply, sqrt(u)", depends_on=("r", "y")),
        real_output("u", "V2", "saturated control signal", depends_on=("r", "y")),
        real_output("u_c", "V2", "computed control signal u_FB - d_hat before saturation", depends_on=("r", "y")),
        real_output("d_hat", "V2", "estimated input disturbance", depends_on=("y",)),
        Variable("u_fb", "local", "Real", "V2", "PI feedback signal u_FB"),
        Variable("integral", "local", "Real", "%.s", "integrator state I of the error"),
        parameter("a", "Real", "1/s", "pole of the nominal model G = b/(s + a)"),
        parameter("b", "Real", "%/(V2.s)", "gain of the nominal model G = b/(s + a)"),
        parameter("Tc", "Real", "s", "time constant of the observer filter Q = 1/(Tc s + 1)"),
        parameter("Kp", "Real", "V2/%", "proportional gain"),
        parameter("Ki", "Real", "V2/(%.s)", "integral gain"),
        parameter("u_min", "Real", "V2", "lower saturation limit of u"),
        parameter("u_max", "Real", "V2", "upper saturation limit of u"),
        parameter("anti_windup", "Boolean", "", "anti-windup feedback on the total signal z = e - (u_c - u)/Kp"),
        parameter("observer", "Boolean", "", "use the disturbance observer (false: plain PI, d_hat = 0)"),
        sample_period(),
    )

    def configure(self):
        params = dob.DobParams(
            a=self.a, b=self.b, Tc=self.Tc, Kp=self.Kp, Ki=self.Ki,
            u_min=self.u_min, u_max=self.u_max, anti_windup=self.anti_windup,
            observer=self.observer,
        )
        problems = params.problems(self.Ts)
        if not problems:
            self._params = params
            self._filters = dob.discretize(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = dob.initial_state(self._filters)

    def outputs(self):
        self._out = out = dob.dob_output(self._params, self._filters, self._x, self.r, self.y)
        self.u_fb, self.d_hat, self.u_c, self.u, self.v = out
        self.integral = self._x.integral

    def advance(self, current_time, step_size):
        if step_size != self._filters.q.dt:
            self._dt = step_size
            self._filters = dob.discretize(self._params, step_size)
        self._x = dob.dob_update(self._params, self._filters, self._x, self._out, self.r, self.y, step_size)
