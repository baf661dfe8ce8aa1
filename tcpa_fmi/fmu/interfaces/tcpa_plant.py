"""Variable table of the TcpaPlant FMU.

y = G(s)[v^2 + d], stepped exactly with v and d held over each step.

Plain data read by the pythonfmu slave ``fmus/TcpaPlant/TcpaPlant.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, state

INTERFACE = FmuInterface(
    name="TcpaPlant",
    description="Hammerstein TCPA model: displacement y = G(s)[v^2 + d], G strictly proper of order 1..3",
    preset=("ch3_2", "plant"),
    variables=(
        real_input("v", "V", "voltage applied to the TCPA"),
        real_input("d", "V2", "input disturbance added to u = v^2"),
        real_output("y", "%", "displacement (contraction strain of the 100 mm actuator)", depends_on=()),
        real_output("u", "V2", "squared-voltage input u = v^2 + d", depends_on=("v", "d")),
        parameter("order", "Integer", "", "order n of G(s), 1..3", tunable=False),
        parameter("a0", "Real", "", "denominator coefficient of s^0 of G(s)"),
        parameter("a1", "Real", "", "denominator coefficient of s^1 of G(s) (orders 2, 3)"),
        parameter("a2", "Real", "", "denominator coefficient of s^2 of G(s) (order 3)"),
        parameter("b0", "Real", "", "numerator coefficient of s^0 of G(s)"),
        parameter("b1", "Real", "", "numerator coefficient of s^1 of G(s) (orders 2, 3)"),
        parameter("b2", "Real", "", "numerator coefficient of s^2 of G(s) (order 3)"),
        parameter("y0", "Real", "%", "initial displacement (model starts at rest at this equilibrium)", tunable=False),
    ),
    continuous_states=(
        state("x1", "%", "model-exchange state 1 of the observable canonical form of G(s): the displacement y"),
        state("x2", "", "model-exchange state 2 of the observable canonical form (orders 2, 3; else 0)"),
        state("x3", "", "model-exchange state 3 of the observable canonical form (order 3; else 0)"),
    ),
)
