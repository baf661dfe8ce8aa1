"""Variable table of the AntagonisticP FMU.

u = sat(Kp (r - y)), v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) (eq. 40).

Plain data read by the pythonfmu slave ``fmus/AntagonisticP/AntagonisticP.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, sample_period

INTERFACE = FmuInterface(
    name="AntagonisticP",
    description="Proportional control of the antagonistic TCPA with the split of eq. 40 (or one element only)",
    preset=("ch4_2", "antagonistic_p"),
    stop_time=30.0,
    variables=(
        real_input("r", "%", "reference displacement"),
        real_input("y", "%", "measured displacement"),
        real_output("v1", "V", "voltage of element 1 (contracts y)", depends_on=("r", "y")),
        real_output("v2", "V", "voltage of element 2 (extends y); 0 with antagonistic = false", depends_on=("r", "y")),
        real_output("u", "V", "saturated control signal u = v1 - v2", depends_on=("r", "y")),
        parameter("Kp", "Real", "V/%", "proportional gain"),
        parameter("v_max", "Real", "V", "voltage limit of each element (v_min = -v_max)"),
        parameter("antagonistic", "Boolean", "", "drive both elements; false = single actuator, v2 = 0"),
        sample_period(),
    ),
    sampled=True,
)
