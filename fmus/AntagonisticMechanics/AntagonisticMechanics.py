"""AntagonisticMechanics FMU: the mechanical model G_FY (one element) or G_FY/2 (pair) of tcpa_fmi.models.antagonistic."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.models import antagonistic
from tcpa_fmi.models.noise import NoiseGenerator


class AntagonisticMechanics(Fmi2Slave):
    """y_true = G_FY,ant (f1 - f2 + f_load), G_FY,ant = G_FY/elements; y = y_true + sensor noise."""

    interface = interfaces.load("AntagonisticMechanics")

    def configure(self):
        params = antagonistic.MechanicsParams(
            b0_fy=self.b0_fy, a1_fy=self.a1_fy, a0_fy=self.a0_fy,
            elements=self.elements, noise_sigma=self.noise_sigma, seed=self.seed,
        )
        problems = params.problems()
        if not problems:
            self._params = params
            self._system = antagonistic.mechanics_system(params, getattr(self, "_dt", STEP_SIZE))
        return problems

    def restart(self):
        self._x = self._system.zero_state()
        self._rng = NoiseGenerator(self._params.seed)
        self._noise = antagonistic.sensor_noise(self._rng, self._params.noise_sigma)

    def outputs(self):
        self.y_true = self._system.output(self._x)
        self.y = self.y_true + self._noise

    def advance(self, current_time, step_size):
        if step_size != self._system.dt:
            self._dt = step_size
            self._system = antagonistic.mechanics_system(self._params, step_size)
        force = antagonistic.net_force(self.f1, self.f2, self.f_load, self._params.elements)
        self._x = self._system.step(self._x, force)
        self._noise = antagonistic.sensor_noise(self._rng, self._params.noise_sigma)
