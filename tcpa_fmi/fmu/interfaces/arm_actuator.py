"""Variable table of the ArmActuator FMU.

tau_th f' + f = K_f v^2: first-order thermal lag from Joule power to generated force, stepped exactly.

Plain data read by the pythonfmu slave ``fmus/ArmActuator/ArmActuator.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_input, real_output, state

INTERFACE = FmuInterface(
    name="ArmActuator",
    description="Generated force of one arm TCPA: first-order thermal lag from p = v^2 to the force f (eq. 56)",
    preset=("ch4_3_arm", "actuator"),
    stop_time=120.0,
    variables=(
        real_input("v", "V", "voltage applied to the TCPA"),
        real_output("f", "N", "generated force", depends_on=()),
        real_output("p", "V2", "squared voltage p = v^2 (Joule power times R)", depends_on=("v",)),
        parameter("K_f", "Real", "N/V2", "static generated force per squared volt"),
        parameter("tau_th", "Real", "s", "thermal time constant"),
    ),
    continuous_states=(
        state("x1", "N", "model-exchange state of the observable canonical form of K_f/(tau_th s + 1): the force f"),
    ),
)
