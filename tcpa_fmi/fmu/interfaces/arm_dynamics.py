"""Variable table of the ArmDynamics FMU.

J_eq theta'' + c_eq theta' + k_eq theta + m g l sin(theta) = r_p (f1 - f2), RK4 with f1, f2 held.

Plain data read by the pythonfmu slave ``fmus/ArmDynamics/ArmDynamics.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, state

INTERFACE = FmuInterface(
    name="ArmDynamics",
    description=("One-link robot arm pulled by two antagonistic TCPAs through a pulley (eqs. 54-62): "
                   "generated forces in, angle and imposed actuator contractions out"),
    preset=("ch4_3_arm", "arm"),
    stop_time=120.0,
    variables=(
        real_input("f1", "N", "generated force of actuator 1 (positive torque)"),
        real_input("f2", "N", "generated force of actuator 2 (negative torque)"),
        real_output("theta", "rad", "link angle from the hanging equilibrium", depends_on=()),
        real_output("omega", "rad/s", "angular velocity of the link", depends_on=()),
        real_output("y1", "%", "contraction imposed on actuator 1, r_p theta (1 % = 1 mm of the 100 mm TCPA)", depends_on=()),
        real_output("y2", "%", "contraction imposed on actuator 2, -r_p theta", depends_on=()),
        parameter("J", "Real", "kg.m2", "moment of inertia of the link about its centre of mass"),
        parameter("m", "Real", "kg", "link mass"),
        parameter("l", "Real", "m", "distance from the pivot to the link's centre of mass"),
        parameter("c", "Real", "N.m.s/rad", "viscous friction of the pivot"),
        parameter("g", "Real", "m/s2", "gravitational acceleration (0: arm in a horizontal plane)"),
        parameter("r_p", "Real", "m", "pulley radius"),
        parameter("m_a", "Real", "kg", "moving mass of each actuator (eq. 54)"),
        parameter("d", "Real", "N.s/m", "damping of each actuator (eq. 54)"),
        parameter("k", "Real", "N/m", "stiffness of each actuator (eq. 54)"),
        parameter("theta0", "Real", "rad", "initial angle (at rest)", tunable=False),
    ),
    continuous_states=(
        state("x_theta", "rad", "model-exchange state: the link angle theta"),
        state("x_omega", "rad/s", "model-exchange state: the angular velocity omega"),
    ),
)
