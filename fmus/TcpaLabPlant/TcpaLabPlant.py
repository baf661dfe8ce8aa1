"""TcpaLabPlant FMU: the virtual bench of tcpa_fmi.models.lab_plant."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import Variable, parameter, real_input, real_output, sample_period, state
from tcpa_fmi.models import lab_plant


class TcpaLabPlant(Fmi2Slave):
    """Nonlinear thermal + mechanical TCPA with coil contact and seeded sensor noise (SPEC 1.2)."""

    description = (
        "Lab plant: Cv dT' = v^2/R(T) - h(dT, wind) Sc dT, m y'' + d y' + k y = c dT - load, "
        "y <= y_max, measured y with seeded Gaussian noise"
    )
    preset = ("lab_ch3_2", "lab_plant")
    variables = (
        real_input("v", "V", "voltage applied to the TCPA"),
        real_input("load", "N", "extra load force on top of the nominal weight (positive stretches)"),
        real_input("wind", "m/s", "wind speed over the actuator"),
        real_output("y", "%", "measured displacement: true displacement plus sensor noise", depends_on=()),
        real_output("y_true", "%", "true displacement (contraction strain of the 100 mm actuator)", depends_on=()),
        real_output("T", "degC", "actuator temperature", depends_on=()),
        Variable("dT", "local", "Real", "K", "temperature rise over ambient"),
        Variable("y_dot", "local", "Real", "%/s", "displacement rate"),
        parameter("Cv", "Real", "J/K", "effective heat capacity"),
        parameter("R0", "Real", "ohm", "electrical resistance at ambient temperature"),
        parameter("alpha_R", "Real", "1/K", "temperature coefficient of the resistance"),
        parameter("Sc", "Real", "m2", "cooling surface"),
        parameter("h0", "Real", "W/(m2.K)", "constant part of the heat transfer coefficient"),
        parameter("h_nat", "Real", "W/(m2.K)", "natural convection coefficient at dT = 1 K (grows as dT^(1/4))"),
        parameter("h_wind", "Real", "W/(m2.K)", "forced convection coefficient at 1 m/s (grows as sqrt(wind))"),
        parameter("m", "Real", "kg", "moving mass (actuator and nominal weight)"),
        parameter("d", "Real", "N.s/m", "damping"),
        parameter("k", "Real", "N/m", "stiffness"),
        parameter("c", "Real", "N/K", "thermal contraction force per kelvin"),
        parameter("y_max", "Real", "%", "contraction at coil-coil contact"),
        parameter("sigma", "Real", "%", "standard deviation of the displacement sensor noise"),
        parameter("seed", "Integer", "", "seed of the sensor noise (same seed, same noise)", tunable=False),
        parameter("T_amb", "Real", "degC", "ambient temperature", tunable=False),
        sample_period(),
    )
    continuous_states = (
        state("x_dT", "K", "model-exchange state: temperature rise over ambient"),
        state("x_y", "%", "model-exchange state: true displacement"),
        state("x_y_dot", "%/s", "model-exchange state: displacement rate"),
    )
    event_indicators = 1
    """Model exchange: y_max - y while free, the contact acceleration while the coil is solid."""

    def configure(self):
        params = lab_plant.LabPlantParams(
            Cv=self.Cv, R0=self.R0, alpha_R=self.alpha_R, Sc=self.Sc,
            h0=self.h0, h_nat=self.h_nat, h_wind=self.h_wind,
            m=self.m, d=self.d, k=self.k, c=self.c, y_max=self.y_max,
            sigma=self.sigma, seed=self.seed, T_amb=self.T_amb,
        )
        problems = params.problems()
        if not problems:
            self._params = params
            self._n_sub = {STEP_SIZE: lab_plant.substeps(params, STEP_SIZE)}
        return problems

    def restart(self):
        self._rng = lab_plant.make_rng(self._params)
        self._x = lab_plant.initial_state(self._params, self._rng)

    def outputs(self):
        x = self._x
        self.y, self.y_true, self.T = lab_plant.lab_output(self._params, x)
        self.dT, self.y_dot = x.dT, x.y_dot

    def advance(self, current_time, step_size):
        n_sub = self._n_sub.get(step_size)
        if n_sub is None:
            n_sub = self._n_sub[step_size] = lab_plant.substeps(self._params, step_size)
        self._x = lab_plant.lab_update(
            self._params, self._x, self.v, self.load, self.wind, step_size, self._rng, n_sub,
        )
