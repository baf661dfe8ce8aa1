"""ForeignPlant (tests/fmus/foreign), the FMU the foreign-FMU tests use, against its equations in closed form.

It must be a valid FMU by FMPy's checks, and in FMPy's own simulation (co-simulation: the FMU's exact ZOH;
model exchange: FMPy's CVODE) give what partial fractions of G give (:mod:`tests.fmus.foreign.closed_form`),
FMI 2.0 and 3.0 alike.  The bounds are about 10x what was measured (2.6 % range, 5 s):

- CS: 1.0e-12 of the range (round-off of the 4x4 matrix exponential and of the closed form itself);
- ME, CVODE at rtol 1e-8: 8.7e-8 of the range; its state event (the contact) at 5.9e-8 s from the closed
  form's crossing time.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from tests.fmus.foreign.build import C0, CONTACT_LIMIT, GAIN, build_foreign_fmu
from tests.fmus.foreign.closed_form import crossing_time, held_response, unit_step

SWITCH_TIMES = (0.0, 0.5, 1.5, 3.0)
VOLTAGES = (0.0, 4.0, 7.0, 2.0)
"""A voltage held piecewise constant [s], [V]: up, further up, down."""
STOP_TIME = 5.0
STEP = 1e-3
CS_BOUND = 1e-11
"""Largest |position - closed form| / range in co-simulation (measured 1.0e-12)."""
ME_RTOL = 1e-8
ME_BOUND = 1e-6
"""Largest |position - closed form| / range in model exchange with CVODE at ME_RTOL (measured 8.7e-8)."""
EVENT_BOUND = 6e-7
"""|contact time - closed-form crossing time| [s] with CVODE at ME_RTOL (measured 5.9e-8 s)."""

INTERFACES = ("CoSimulation", "ModelExchange")


def held_input(switch_times, voltages, stop_time: float) -> np.ndarray:
    """FMPy input array of a voltage held piecewise constant (a repeated time marks each step)."""
    rows = []
    for k, (start, voltage) in enumerate(zip(switch_times, voltages)):
        if k:
            rows.append((start, voltages[k - 1]))
        rows.append((start, voltage))
    rows.append((stop_time, voltages[-1]))
    return np.array(rows, dtype=[("time", np.float64), ("voltage", np.float64)])


def simulate(fmu, interface: str, inputs: np.ndarray, stop_time: float = STOP_TIME) -> np.ndarray:
    return simulate_fmu(str(fmu), fmi_type=interface, input=inputs, stop_time=stop_time, output_interval=STEP,
                        relative_tolerance=ME_RTOL if interface == "ModelExchange" else None,
                        output=["position", "contact", "power"])


@pytest.mark.parametrize("version", (2, 3))
def test_foreign_fmu_passes_fmpy_validation(foreign_fmus, version):
    assert validate_fmu(str(foreign_fmus[version])) == []


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("version", (2, 3))
def test_position_follows_the_closed_form_for_a_held_voltage(foreign_fmus, version, interface):
    result = simulate(foreign_fmus[version], interface, held_input(SWITCH_TIMES, VOLTAGES, STOP_TIME))
    expected = held_response(result["time"], SWITCH_TIMES, VOLTAGES)
    span = float(np.ptp(expected))
    error = float(np.max(np.abs(result["position"] - expected))) / span
    assert result["time"][-1] == pytest.approx(STOP_TIME)
    assert error < (CS_BOUND if interface == "CoSimulation" else ME_BOUND), f"{interface}: error {error:.3g} of range"
    while_four_volts = (result["time"] > 0.5) & (result["time"] < 1.5)
    assert np.all(result["power"][while_four_volts] == 16.0)  # voltage^2, a direct feedthrough
    assert not result["contact"].any()


def test_ten_volts_stay_clear_of_the_contact_limit():
    """The 10 V the ch3_2 controllers apply at most reach 11.3 %, below the 20 % contact limit: the step response
    rises monotonically to its DC gain (no overshoot), so no held voltage in [0, 10] V reaches the limit."""
    t = np.linspace(0.0, 60.0, 600_001)
    response = 100.0 * unit_step(t)
    assert np.all(np.diff(response) >= -1e-12)
    assert response.max() <= 100.0 * GAIN / C0 < CONTACT_LIMIT


@pytest.mark.parametrize("version", (2, 3))
def test_contact_is_a_state_event_at_the_crossing_time(foreign_fmus, version):
    crossing = crossing_time(CONTACT_LIMIT, 15.0, start=0.5)  # 4.6793 s
    inputs = held_input((0.0, 0.5), (0.0, 15.0), STOP_TIME)
    me = simulate(foreign_fmus[version], "ModelExchange", inputs)
    first = int(np.flatnonzero(me["contact"])[0])
    event_time = float(me["time"][first])  # FMPy records the event's time before and after it
    assert me["time"][first - 1] == event_time
    assert abs(event_time - crossing) < EVENT_BOUND
    assert me["contact"][first:].all()
    cs = simulate(foreign_fmus[version], "CoSimulation", inputs)
    made = float(cs["time"][np.flatnonzero(cs["contact"])[0]])
    assert crossing <= made < crossing + STEP  # the first communication point after the crossing


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("version", (2, 3))
def test_halt_on_contact_ends_the_simulation_at_the_contact(tmp_path, version, interface):
    fmu = build_foreign_fmu(tmp_path, version, halt_on_contact=True)
    result = simulate(fmu, interface, held_input((0.0, 0.5), (0.0, 15.0), STOP_TIME))
    crossing = crossing_time(CONTACT_LIMIT, 15.0, start=0.5)
    bound = STEP if interface == "CoSimulation" else EVENT_BOUND
    assert crossing - bound < result["time"][-1] < crossing + bound
