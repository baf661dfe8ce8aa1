"""AntagonisticMechanics FMU: the mechanical model G_FY (one element) or G_FY/2 (pair) of tcpa_fmi.models.antagonistic."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, sample_period, state
from tcpa_fmi.models import antagonistic
from tcpa_fmi.models.noise import NoiseGenerator


class AntagonisticMechanics(Fmi2Slave):
    """y_true = G_FY,ant (f1 - f2 + f_load), G_FY,ant = G_FY/elements; y = y_true + sensor noise."""

    description = ("Mechanics of the antagonistic TCPA actuator: y = G_FY/2 (f1 - f2 + f_load) for the pair, "
                   "G_FY (f1 + f_load) for one element, plus seeded sensor noise")
    preset = ("ch4_2", "mechanics")
    variables = (
        real_input("f1", "N", "generated force of element 1 (contracts y)"),
        real_input("f2", "N", "generated force of element 2 (extends y; ignored with elements = 1)"),
        real_input("f_load", "N", "external load force (a hung weight m: f_load = -m g)"),
        real_output("y", "%", "measured displacement y_true + sensor noise", depends_on=()),
        real_output("y_true", "%", "displacement of the actuator without sensor noise", depends_on=()),
        parameter("b0_fy", "Real", "", "numerator of G_FY = b0_fy/(s^2 + a1_fy s + a0_fy) of one element [%/(N.s2)] (eq. 41)"),
        parameter("a1_fy", "Real", "1/s", "coefficient of s in the denominator of G_FY (eq. 41)"),
        parameter("a0_fy", "Real", "", "coefficient of s^0 in the denominator of G_FY [1/s2] (eq. 41)"),
        parameter("elements", "Integer", "", "1: single element, G_FY; 2: antagonistic pair, G_FY/2", tunable=False),
        parameter("noise_sigma", "Real", "%", "standard deviation of the displacement sensor noise (0: none)"),
        parameter("seed", "Integer", "", "seed of the sensor noise generator", tunable=False),
        sample_period(),
    )
    continuous_states = (
        state("x1", "%", "model-exchange state 1 of the observable canonical form of G_FY/elements: y_true"),
        state("x2", "%/s", "model-exchange state 2 of the observable canonical form of G_FY/elements"),
    )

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
