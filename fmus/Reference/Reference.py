"""Reference FMU: the reference signals of tcpa_fmi.signals."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi import signals


class Reference(Fmi2Slave):
    """r(t) for the step, pulse, sine, composite and multistep references of the thesis."""

    interface = interfaces.load("Reference")
    params_class = signals.ReferenceParams

    def prepare(self, params):
        self._levels = signals.parse_levels(params.levels) if params.kind == "multistep" else ()

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = start_time

    def restart(self):
        self._t = getattr(self, "_t0", 0.0)

    def outputs(self):
        self.r = signals.reference_value(self._params, self._t, self._levels)

    def advance(self, current_time, step_size):
        # Communication points lie on a grid; rounding to 1 ns removes the
        # last-bit error of current_time + step_size, so a step at t = 1 s
        # switches at exactly the communication point t = 1 s.
        self._t = round(current_time + step_size, 9)
