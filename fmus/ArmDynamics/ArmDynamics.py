"""ArmDynamics FMU: the one-link arm with both actuators' mechanics of tcpa_fmi.models.arm."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.fmu.variables import parameter, real_input, real_output, state
from tcpa_fmi.models import arm


class ArmDynamics(Fmi2Slave):
    """J_eq theta'' + c_eq theta' + k_eq theta + m g l sin(theta) = r_p (f1 - f2), RK4 with f1, f2 held."""

    description = ("One-link robot arm pulled by two antagonistic TCPAs through a pulley (eqs. 54-62): "
                   "generated forces in, angle and imposed actuator contractions out")
    preset = ("ch4_3_arm", "arm")
    stop_time = 120.0
    variables = (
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
    )
    continuous_states = (
        state("x_theta", "rad", "model-exchange state: the link angle theta"),
        state("x_omega", "rad/s", "model-exchange state: the angular velocity omega"),
    )

    def configure(self):
        params = arm.ArmParams(
            J=self.J, m=self.m, l=self.l, c=self.c, g=self.g, r_p=self.r_p,
            m_a=self.m_a, d=self.d, k=self.k, theta0=self.theta0,
        )
        problems = params.problems()
        if not problems:
            self._params = params
        return problems

    def restart(self):
        self._state = arm.initial_state(self._params)

    def outputs(self):
        self.theta, self.omega = self._state
        self.y1, self.y2 = arm.displacements(self._params, self.theta)

    def advance(self, current_time, step_size):
        self._state = arm.arm_step(self._params, self._state, self.f1, self.f2, step_size)
