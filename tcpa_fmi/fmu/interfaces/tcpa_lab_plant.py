"""Variable table of the TcpaLabPlant FMU.

Nonlinear thermal + mechanical TCPA with coil contact and seeded sensor noise (SPEC 1.2).

Plain data read by the pythonfmu slave ``fmus/TcpaLabPlant/TcpaLabPlant.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import (SENSOR_PERIOD_DESCRIPTION, FmuInterface, Variable, parameter, real_input, real_output,
                                    sample_period, state)

INTERFACE = FmuInterface(
    name="TcpaLabPlant",
    description=(
        "Lab plant: Cv dT' = v^2/R(T) - h(dT, wind) Sc dT, m y'' + d y' + k y = c dT - load, "
        "y <= y_max, measured y with seeded Gaussian noise"
    ),
    preset=("lab_ch3_2", "lab_plant"),
    variables=(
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
        sample_period(description=SENSOR_PERIOD_DESCRIPTION),
    ),
    continuous_states=(
        state("x_dT", "K", "model-exchange state: temperature rise over ambient"),
        state("x_y", "%", "model-exchange state: true displacement"),
        state("x_y_dot", "%/s", "model-exchange state: displacement rate"),
    ),
    # Model exchange: y_max - y while free, the contact acceleration while the coil is solid.
    event_indicators=1,
)
