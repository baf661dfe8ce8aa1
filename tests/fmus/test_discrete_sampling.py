"""One behaviour per model: a discrete block samples at its own Ts in co-simulation as in model exchange.

PiController with anti-windup, r = 10, y = 0 (u saturates at u_max): u_c and the integral at t = 1 s are
the same in CS at h = 1 ms (1000 steps of one sample), in CS at h = 10 ms (100 steps of ten samples with
the inputs held) and in ME (FMPy, a time event per sample), and equal the closed form of the saturated
anti-windup loop, I_k = (u_max/Ki) (1 - (1 - Ts Ki/Kp)^k).  A communication step that is not a whole
number of samples is refused with a message naming h and Ts.
"""

from __future__ import annotations

import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

from tests.fmus.fmu_stepper import FmuStepper, LoggedFmu
from tests.fmus.messages import same_message

TS, KP, KI, U_MAX = 0.001, 80.0, 20.0, 100.0
CASE = {"Ts": TS, "Kp": KP, "Ki": KI, "u_min": 0.0, "u_max": U_MAX, "anti_windup": True, "r": 10.0, "y": 0.0}


def co_simulation(native_fmu_dir, h):
    """u_c, integral and u at t = 1 s, stepping at h."""
    fmu = FmuStepper(native_fmu_dir / "PiController.fmu", CASE, f"cs{h}")
    try:
        for _ in range(round(1.0 / h)):
            fmu.step(h)
        return fmu.get("u_c", "integral", "u")
    finally:
        fmu.close()


def test_pi_controller_samples_at_ts_in_cs_at_any_multiple_of_ts_and_in_me(native_fmu_dir):
    fine, coarse = co_simulation(native_fmu_dir, 0.001), co_simulation(native_fmu_dir, 0.010)
    res = simulate_fmu(str(native_fmu_dir / "PiController.fmu"), fmi_type="ModelExchange", stop_time=1.0,
                       output_interval=0.01, start_values=CASE, output=["u_c", "integral", "u"])
    me = [float(res[name][-1]) for name in ("u_c", "integral", "u")]
    assert float(res["time"][-1]) == 1.0
    integral = (U_MAX / KI) * (1.0 - (1.0 - TS * KI / KP) ** 1000)  # 1000 samples in [0, 1 s)
    assert fine[2] == coarse[2] == me[2] == U_MAX  # saturated
    for got in (fine, coarse, me):
        assert abs(got[0] - fine[0]) <= 1e-12 * abs(fine[0]) and abs(got[1] - fine[1]) <= 1e-12 * abs(fine[1])
    assert fine[1] == pytest.approx(integral, rel=1e-10)
    assert fine[0] == pytest.approx(KP * 10.0 + KI * integral, rel=1e-10)


def test_a_step_that_is_not_a_multiple_of_ts_is_refused_with_h_and_ts(native_fmu_dir):
    fmu = LoggedFmu(native_fmu_dir / "PiController.fmu", instance_name="PiController")
    try:
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        fmu.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.003 * (1 + 1e-12))  # whole: 3 Ts
        with pytest.raises(FMICallException) as error:
            fmu.fmu.doStep(currentCommunicationPoint=0.003, communicationStepSize=0.0015)
        assert error.value.status == fmi2Error
        assert same_message(fmu.messages[-1], "PiController: communication step h = 0.0015 is not a multiple of "
                                              "the sample period Ts = 0.001")
    finally:
        fmu.fmu.freeInstance()
