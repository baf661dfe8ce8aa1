"""Variable table of the DobPiController FMU.

u_c = u_FB - d_hat, d_hat = Q G^-1 y - Q u, u = sat(u_c), v = sqrt(u) (eqs. 20-28, 30).

Plain data read by the pythonfmu slave ``fmus/DobPiController/DobPiController.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, Variable, parameter, real_input, real_output, sample_period

INTERFACE = FmuInterface(
    name="DobPiController",
    description=(
        "PI controller with a disturbance observer: nominal G = b/(s + a), Q = 1/(Tc s + 1), "
        "d_hat = Q G^-1 y - Q u, u_c = u_FB - d_hat, v = sqrt(sat(u_c))"
    ),
    preset=("ch3_3", "dob"),
    variables=(
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v", "V", "voltage to apply, sqrt(u)", depends_on=("r", "y")),
        real_output("u", "V2", "saturated control signal", depends_on=("r", "y")),
        real_output("u_c", "V2", "computed control signal u_FB - d_hat before saturation", depends_on=("r", "y")),
        real_output("d_hat", "V2", "estimated input disturbance", depends_on=("y",)),
        Variable("u_fb", "local", "Real", "V2", "PI feedback signal u_FB"),
        Variable("integral", "local", "Real", "%.s", "integrator state I of the error"),
        parameter("a", "Real", "1/s", "pole of the nominal model G = b/(s + a)"),
        parameter("b", "Real", "%/(V2.s)", "gain of the nominal model G = b/(s + a)"),
        parameter("Tc", "Real", "s", "time constant of the observer filter Q = 1/(Tc s + 1)"),
        parameter("Kp", "Real", "V2/%", "proportional gain"),
        parameter("Ki", "Real", "V2/(%.s)", "integral gain"),
        parameter("u_min", "Real", "V2", "lower saturation limit of u"),
        parameter("u_max", "Real", "V2", "upper saturation limit of u"),
        parameter("anti_windup", "Boolean", "", "anti-windup feedback on the total signal z = e - (u_c - u)/Kp"),
        parameter("observer", "Boolean", "", "use the disturbance observer (false: plain PI, d_hat = 0)"),
        sample_period(),
    ),
    sampled=True,
)
