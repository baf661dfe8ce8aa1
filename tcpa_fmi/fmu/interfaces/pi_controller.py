"""Variable table of the PiController FMU.

u_c = Kp e + Ki I, u = sat(u_c), v = sqrt(u); anti-windup z = e - (u_c - u)/Kp (eqs. 13-16).

Plain data read by the pythonfmu slave ``fmus/PiController/PiController.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, Variable, parameter, real_input, real_output, sample_period

INTERFACE = FmuInterface(
    name="PiController",
    description="Discrete PI controller with optional anti-windup (eq. 16) and inverse Joule compensator v = sqrt(u)",
    preset=("ch3_2", "pi"),
    variables=(
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v", "V", "voltage to apply: sqrt(u) with the compensator, else u", depends_on=("r", "y")),
        real_output("u", "V2", "saturated control signal", depends_on=("r", "y")),
        real_output("u_c", "V2", "computed control signal before saturation", depends_on=("r", "y")),
        Variable("integral", "local", "Real", "%.s", "integrator state I of the error"),
        parameter("Kp", "Real", "V2/%", "proportional gain"),
        parameter("Ki", "Real", "V2/(%.s)", "integral gain"),
        parameter("u_min", "Real", "V2", "lower saturation limit of u"),
        parameter("u_max", "Real", "V2", "upper saturation limit of u"),
        parameter("anti_windup", "Boolean", "", "use the anti-windup feedback of eq. 16"),
        parameter("sqrt_compensation", "Boolean", "", "output v = sqrt(u) (eq. 13) instead of v = u"),
        sample_period(),
    ),
    sampled=True,
)
