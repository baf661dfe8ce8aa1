"""Variable table of the ArmPiAw FMU.

u_c = Kp e + Ki I, u = sat(u_c) in [-v_max, v_max] split onto v1, v2; z = e - (u_c - u)/Kp.

Plain data read by the pythonfmu slave ``fmus/ArmPiAw/ArmPiAw.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, Variable, parameter, real_input, real_output, sample_period

INTERFACE = FmuInterface(
    name="ArmPiAw",
    description="PI control with anti-windup (eq. 16) of the robot-arm angle, output split onto two TCPAs (eq. 40)",
    preset=("ch4_3_arm", "arm_pi_aw"),
    stop_time=120.0,
    variables=(
        real_input("r", "rad", "reference link angle"),
        real_input("theta", "rad", "measured link angle"),
        real_output("v1", "V", "voltage of actuator 1 (positive torque)", depends_on=("r", "theta")),
        real_output("v2", "V", "voltage of actuator 2 (negative torque)", depends_on=("r", "theta")),
        real_output("u", "V", "saturated control signal u = v1 - v2", depends_on=("r", "theta")),
        real_output("u_c", "V", "computed control signal before saturation", depends_on=("r", "theta")),
        Variable("integral", "local", "Real", "rad.s", "integrator state I of the angle error"),
        parameter("Kp", "Real", "V/rad", "proportional gain"),
        parameter("Ki", "Real", "V/(rad.s)", "integral gain"),
        parameter("v_max", "Real", "V", "voltage limit of each actuator (u in [-v_max, v_max])"),
        parameter("anti_windup", "Boolean", "", "use the anti-windup feedback of eq. 16"),
        sample_period(),
    ),
    sampled=True,
)
