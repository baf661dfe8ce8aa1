"""Variable table of the ImcController FMU.

e_M = y - G_D u, u_c = G_C (r - e_M), G_C = F G_D^-1, u = sat(u_c), v = sqrt(u) (eqs. 34-39).

Plain data read by the pythonfmu slave ``fmus/ImcController/ImcController.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, sample_period

INTERFACE = FmuInterface(
    name="ImcController",
    description=(
        "Internal model control: G_D = b0/(s^3 + a2 s^2 + a1 s + a0), F = 1/(lambda s + 1)^3, "
        "G_C = F/G_D, e_M = y - G_D u, u_c = G_C (r - e_M); feedforward = true cuts e_M (u_c = G_C r)"
    ),
    preset=("ch3_4", "imc"),
    variables=(
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v", "V", "voltage to apply, sqrt(u)", depends_on=("r", "y")),
        real_output("u", "V2", "saturated control signal", depends_on=("r", "y")),
        real_output("u_c", "V2", "computed control signal G_C (r - e_M) before saturation", depends_on=("r", "y")),
        real_output("e_M", "%", "model error y - G_D u (0 with feedforward = true)", depends_on=("y",)),
        real_output("y_desired", "%", "desired displacement: r through the discrete cascade G_D G_C (= F r up to "
                    "the 1 ms sampling)", depends_on=()),
        parameter("lambda", "Real", "s", "time constant of the reference model F = 1/(lambda s + 1)^3"),
        parameter("a0", "Real", "1/s3", "model denominator coefficient of s^0"),
        parameter("a1", "Real", "1/s2", "model denominator coefficient of s^1"),
        parameter("a2", "Real", "1/s", "model denominator coefficient of s^2"),
        parameter("b0", "Real", "%/(V2.s3)", "model numerator G_D = b0/(s^3 + a2 s^2 + a1 s + a0)"),
        parameter("u_min", "Real", "V2", "lower saturation limit of u"),
        parameter("u_max", "Real", "V2", "upper saturation limit of u"),
        parameter("feedforward", "Boolean", "", "cut the feedback path: e_M = 0, u_c = G_C r (SPEC 2.4)"),
        sample_period(),
    ),
    sampled=True,
)
