"""Variable table of the TcpaForce FMU.

f = G_VF v with G_VF = G_VY / G_FY biproper (eqs. 41-43), stepped exactly with v held.

Plain data read by the pythonfmu slave ``fmus/TcpaForce/TcpaForce.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, state

INTERFACE = FmuInterface(
    name="TcpaForce",
    description="Generated force of one TCPA element: f = (G_VY/G_FY) v, biproper (direct feedthrough from v)",
    preset=("ch4_2", "force"),
    variables=(
        real_input("v", "V", "voltage applied to the TCPA element"),
        real_output("f", "N", "generated force f = G_VF v", depends_on=("v",)),
        parameter("b0_vy", "Real", "", "numerator of G_VY = b0_vy/(s^2 + a1_vy s + a0_vy) [%/(V.s2)] (eq. 42)"),
        parameter("a1_vy", "Real", "1/s", "coefficient of s in the denominator of G_VY (eq. 42)"),
        parameter("a0_vy", "Real", "", "coefficient of s^0 in the denominator of G_VY [1/s2] (eq. 42)"),
        parameter("b0_fy", "Real", "", "numerator of G_FY = b0_fy/(s^2 + a1_fy s + a0_fy) [%/(N.s2)] (eq. 41)"),
        parameter("a1_fy", "Real", "1/s", "coefficient of s in the denominator of G_FY (eq. 41)"),
        parameter("a0_fy", "Real", "", "coefficient of s^0 in the denominator of G_FY [1/s2] (eq. 41)"),
    ),
    continuous_states=(
        state("x1", "N", "model-exchange state 1 of the observable canonical form of G_VF: f = x1 + D v"),
        state("x2", "", "model-exchange state 2 of the observable canonical form of G_VF"),
    ),
)
