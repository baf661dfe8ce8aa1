"""Variable table of the Reference FMU.

r(t) for the step, pulse, sine, composite and multistep references of the thesis.

Plain data read by the pythonfmu slave ``fmus/Reference/Reference.py``, the native C
generator (:mod:`tcpa_fmi.fmu.native`), the model descriptions and the tests.
"""

from tcpa_fmi.fmu.variables import FmuInterface, parameter, real_output

INTERFACE = FmuInterface(
    name="Reference",
    description="Reference signal r(t): step, pulse (square wave), sine, composite (two sines) or multistep",
    preset=("ch3_2", "reference"),
    variables=(
        real_output("r", "%", "reference displacement at the current communication point", depends_on=()),
        parameter("kind", "String", "", "signal kind: step, pulse, sine, composite or multistep", tunable=False),
        parameter("offset", "Real", "%", "base value, held before start_time"),
        parameter("amplitude", "Real", "%", "step height, pulse height or sine amplitude"),
        parameter("start_time", "Real", "s", "time the signal leaves offset"),
        parameter("period", "Real", "s", "pulse period"),
        parameter("duty", "Real", "", "fraction of the pulse period spent high (high first)"),
        parameter("frequency", "Real", "Hz", "sine frequency"),
        parameter("phase", "Real", "rad", "sine phase"),
        parameter("amplitude2", "Real", "%", "amplitude of the second sine (composite)"),
        parameter("frequency2", "Real", "Hz", "frequency of the second sine (composite)"),
        parameter("levels", "String", "", "multistep levels in %, separated by spaces", tunable=False),
        parameter("hold", "Real", "s", "duration of each multistep level"),
    ),
)
