"""AntagonisticMechanics FMU: the mechanical model G_FY (one element) or G_FY/2 (pair) of tcpa_fmi.models.antagonistic."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import LtiSlave as Fmi2Slave
from tcpa_fmi.models import antagonistic
from tcpa_fmi.models.noise import NoiseGenerator


class AntagonisticMechanics(Fmi2Slave):
    """y_true = G_FY,ant (f1 - f2 + f_load), G_FY,ant = G_FY/elements; y = y_true + sensor noise."""

    interface = interfaces.load("AntagonisticMechanics")
    params_class = antagonistic.MechanicsParams
    discretize = staticmethod(antagonistic.mechanics_system)

    def restart(self):
        super().restart()
        self._rng = NoiseGenerator(self._params.seed)
        self._noise = antagonistic.sensor_noise(self._rng, self._params.noise_sigma)

    def outputs(self):
        self.y_true = self._system.output(self._x)
        self.y = self.y_true + self._noise

    def advance(self, current_time, step_size):
        self.step_block(step_size, antagonistic.net_force(self.f1, self.f2, self.f_load, self._params.elements))
        self._noise = antagonistic.sensor_noise(self._rng, self._params.noise_sigma)
