"""Pid2Dof FMU: feedforward plus pole-placement PID of tcpa_fmi.controllers.pid2dof."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, sample_period
from tcpa_fmi.controllers import pid2dof


class Pid2Dof(Fmi2Slave):
    """u = G_FF r + PID(G_r r - y), gains placed from the model at initialisation (eqs. 44-53), split by eq. 40."""

    description = ("2-DOF PID of the antagonistic TCPA: feedforward G_OL^-1 G_r plus a PID with filtered "
                   "derivative on G_r r - y, gains by pole placement from the model (eqs. 44-53)")
    preset = ("ch4_2", "pid2dof")
    stop_time = 30.0
    variables = (
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v1", "V", "voltage of element 1 (contracts y)", depends_on=("r", "y")),
        real_output("v2", "V", "voltage of element 2 (extends y)", depends_on=("r", "y")),
        real_output("u", "V", "saturated control signal u = v1 - v2", depends_on=("r", "y")),
        real_output("y_ref", "%", "reference model output G_r r", depends_on=()),
        real_output("u_ff", "V", "feedforward voltage G_FF r", depends_on=("r",)),
        real_output("u_fb", "V", "PID voltage on G_r r - y (0 with feedback = false)", depends_on=("y",)),
        real_output("Kp", "V/%", "proportional gain from pole placement (eq. 49)", depends_on=()),
        real_output("Ki", "V/(%.s)", "integral gain from pole placement (eq. 51)", depends_on=()),
        real_output("Kd", "V.s/%", "derivative gain from pole placement (eq. 50)", depends_on=()),
        parameter("b0", "Real", "", "numerator of the design model G_OL = b0/(s^2 + a1 s + a0) [%/(V.s2)] (eq. 45)"),
        parameter("a1", "Real", "1/s", "coefficient of s in the denominator of G_OL (eq. 45)"),
        parameter("a0", "Real", "", "coefficient of s^0 in the denominator of G_OL [1/s2] (eq. 45)"),
        parameter("p1_re", "Real", "1/s", "real part of desired closed-loop pole p1"),
        parameter("p1_im", "Real", "1/s", "imaginary part of desired closed-loop pole p1"),
        parameter("p2_re", "Real", "1/s", "real part of desired closed-loop pole p2"),
        parameter("p2_im", "Real", "1/s", "imaginary part of desired closed-loop pole p2"),
        parameter("p3_re", "Real", "1/s", "real part of desired closed-loop pole p3"),
        parameter("p3_im", "Real", "1/s", "imaginary part of desired closed-loop pole p3"),
        parameter("Ts_r", "Real", "s", "time constant of the reference model G_r = 1/(Ts_r s + 1)^2 (eq. 44)"),
        parameter("Tf", "Real", "s", "time constant of the derivative filter Kd s/(Tf s + 1)"),
        parameter("v_max", "Real", "V", "voltage limit of each element (v_min = -v_max)"),
        parameter("feedback", "Boolean", "", "add the PID; false = feedforward alone"),
        sample_period(),
    )

    def configure(self):
        params = pid2dof.Pid2DofParams(
            b0=self.b0, a1=self.a1, a0=self.a0,
            poles=(complex(self.p1_re, self.p1_im), complex(self.p2_re, self.p2_im),
                   complex(self.p3_re, self.p3_im)),
            Ts_r=self.Ts_r, Tf=self.Tf, v_max=self.v_max, feedback=self.feedback,
        )
        problems = params.problems()
        if not problems:
            self._ctrl = pid2dof.design(params, getattr(self, "_dt", STEP_SIZE))
            self.Kp, self.Ki, self.Kd = self._ctrl.gains.Kp, self._ctrl.gains.Ki, self._ctrl.gains.Kd
        return problems

    def restart(self):
        self._state = pid2dof.initial_state(self._ctrl)

    def outputs(self):
        self._out = out = pid2dof.pid2dof_output(self._ctrl, self._state, self.r, self.y)
        self.y_ref, self.u_ff, self.u_fb = out.y_ref, out.u_ff, out.u_fb
        self.u, self.v1, self.v2 = out.u, out.v1, out.v2

    def advance(self, current_time, step_size):
        if step_size != self._ctrl.dt:
            self._dt = step_size
            self._ctrl = pid2dof.design(self._ctrl.params, step_size)
        self._state = pid2dof.pid2dof_update(self._ctrl, self._state, self._out, self.r, step_size)
