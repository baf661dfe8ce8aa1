"""Variable table of the AntagonisticMechanics FMU.

y_true = G_FY,ant (f1 - f2 + f_load), G_FY,ant = G_FY/elements; y = y_true + sensor noise.

Plain data read by the pythonfmu slave ``fmus/AntagonisticMechanics/AntagonisticMechanics.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import (SENSOR_PERIOD_DESCRIPTION, FmuInterface, parameter, real_input, real_output,
                                    sample_period, state)

INTERFACE = FmuInterface(
    name="AntagonisticMechanics",
    description=("Mechanics of the antagonistic TCPA actuator: y = G_FY/2 (f1 - f2 + f_load) for the pair, "
                   "G_FY (f1 + f_load) for one element, plus seeded sensor noise"),
    preset=("ch4_2", "mechanics"),
    variables=(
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
        sample_period(description=SENSOR_PERIOD_DESCRIPTION),
    ),
    continuous_states=(
        state("x1", "%", "model-exchange state 1 of the observable canonical form of G_FY/elements: y_true"),
        state("x2", "%/s", "model-exchange state 2 of the observable canonical form of G_FY/elements"),
    ),
)
