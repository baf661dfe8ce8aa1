"""Variable table of the Pid2Dof FMU.

u = G_FF r + PID(G_r r - y), gains placed from the model at initialisation (eqs. 44-53), split by eq. 40.

Plain data read by the pythonfmu slave ``fmus/Pid2Dof/Pid2Dof.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, sample_period

INTERFACE = FmuInterface(
    name="Pid2Dof",
    description=("2-DOF PID of the antagonistic TCPA: feedforward G_OL^-1 G_r plus a PID with filtered "
                   "derivative on G_r r - y, gains by pole placement from the model (eqs. 44-53)"),
    preset=("ch4_2", "pid2dof"),
    stop_time=30.0,
    variables=(
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v1", "V", "voltage of element 1 (contracts y)", depends_on=("r", "y")),
        real_output("v2", "V", "voltage of element 2 (extends y)", depends_on=("r", "y")),
        real_output("u", "V", "saturated control signal u = v1 - v2", depends_on=("r", "y")),
        real_output("y_ref", "%", "reference model output G_r r", depends_on=()),
        real_output("u_ff", "V", "feedforward voltage G_FF r", depends_on=("r",)),
        real_output("u_fb", "V", "PID voltage on G_r r - y (0 with feedback = false)", depends_on=("y",)),
        real_output("Kp", "V/%", "proportional gain from pole placement (eq. 49)", depends_on=()),
        real_output("Ki", "V/(%.s)", "integral gain from pole placement (eq. 51)", depends_on=()),
        real_output("Kd", "V.s/%", "derivative gain from pole placement (eq. 50)", depends_on=()),
        parameter("b0", "Real", "", "numerator of the design model G_OL = b0/(s^2 + a1 s + a0) [%/(V.s2)] (eq. 45)"),
        parameter("a1", "Real", "1/s", "coefficient of s in the denominator of G_OL (eq. 45)"),
        parameter("a0", "Real", "", "coefficient of s^0 in the denominator of G_OL [1/s2] (eq. 45)"),
        parameter("p1_re", "Real", "1/s", "real part of desired closed-loop pole p1"),
        parameter("p1_im", "Real", "1/s", "imaginary part of desired closed-loop pole p1"),
        parameter("p2_re", "Real", "1/s", "real part of desired closed-loop pole p2"),
        parameter("p2_im", "Real", "1/s", "imaginary part of desired closed-loop pole p2"),
        parameter("p3_re", "Real", "1/s", "real part of desired closed-loop pole p3"),
        parameter("p3_im", "Real", "1/s", "imaginary part of desired closed-loop pole p3"),
        parameter("Ts_r", "Real", "s", "time constant of the reference model G_r = 1/(Ts_r s + 1)^2 (eq. 44)"),
        parameter("Tf", "Real", "s", "time constant of the derivative filter Kd s/(Tf s + 1)"),
        parameter("v_max", "Real", "V", "voltage limit of each element (v_min = -v_max)"),
        parameter("feedback", "Boolean", "", "add the PID; false = feedforward alone"),
        sample_period(),
    ),
    sampled=True,
)
