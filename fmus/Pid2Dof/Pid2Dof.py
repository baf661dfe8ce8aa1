"""Pid2Dof FMU: feedforward plus pole-placement PID of tcpa_fmi.controllers.pid2dof."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.controllers import pid2dof


class Pid2Dof(Fmi2Slave):
    """u = G_FF r + PID(G_r r - y), gains placed from the model at initialisation (eqs. 44-53), split by eq. 40."""

    interface = interfaces.load("Pid2Dof")
    params_class = pid2dof.Pid2DofParams

    def make_params(self):
        return pid2dof.Pid2DofParams(
            b0=self.b0, a1=self.a1, a0=self.a0,
            poles=(complex(self.p1_re, self.p1_im), complex(self.p2_re, self.p2_im),
                   complex(self.p3_re, self.p3_im)),
            Ts_r=self.Ts_r, Tf=self.Tf, v_max=self.v_max, feedback=self.feedback,
        )

    def prepare(self, params):
        self._ctrl = pid2dof.design(params, self.Ts)
        self.Kp, self.Ki, self.Kd = self._ctrl.gains.Kp, self._ctrl.gains.Ki, self._ctrl.gains.Kd

    def restart(self):
        self._state = pid2dof.initial_state(self._ctrl)

    def outputs(self):
        self._out = out = pid2dof.pid2dof_output(self._ctrl, self._state, self.r, self.y)
        self.y_ref, self.u_ff, self.u_fb = out.y_ref, out.u_ff, out.u_fb
        self.u, self.v1, self.v2 = out.u, out.v1, out.v2

    def advance(self, current_time, step_size):
        self._state = pid2dof.pid2dof_update(self._ctrl, self._state, self._out, self.r, step_size)
