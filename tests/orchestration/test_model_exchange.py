"""Model exchange in a scenario: ``interface = "me"`` with ``solver = { method, step, rtol }``, in both loops.

Bounds as measured (this machine, horizons of 2 s): every own FMU of the shipped scenarios in ME with
RK4 at step 1e-4 (TcpaLabPlant at its CS RK4 sub-step) reproduces its CS run within 1e-9 of each signal's range
(measured: discrete blocks and sources bit for bit or to 4.4e-16, their outputs that depend on no input
included; the plants up to 6.2e-12); ForeignPlant in ME against its closed form within 1e-12 of range
(measured 5e-14); its contact event within 1e-6 s of the closed-form crossing (measured 1e-10 s with RK4).
"""

from __future__ import annotations

import logging
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import parse_scenario

from tcpa_fmi.models import lab_plant
from tests.fmus.foreign.build import build_foreign_fmu
from tests.fmus.foreign.closed_form import crossing_time, held_response

SCENARIOS = Path(__file__).resolve().parents[2] / "orchestration" / "scenarios"
RK4 = {"method": "rk4", "step": 1e-4}


def _scenario(name: str, stop_time: float, me: dict[str, dict | None], edit=None):
    """A shipped scenario cut to ``stop_time`` [s] (its metrics, claims, figures and later events left out), with the
    components of ``me`` in model exchange (each with its solver table, or None for the defaults)."""
    path = SCENARIOS / f"{name}.toml"
    data = tomllib.loads(path.read_text())
    data["stop_time"] = stop_time
    for key in ("metrics", "claims", "figures", "fra", "identify"):
        data.pop(key, None)
    data["events"] = [e for e in data.get("events", []) if e["time"] <= stop_time]
    for component, solver in me.items():
        data["components"][component]["interface"] = "me"
        if solver is not None:
            data["components"][component]["solver"] = solver
    if edit is not None:
        edit(data)
    return parse_scenario(path, data)


def _run(scenario, fmu_dir: Path, loop: str = "native") -> dict:
    with Master(scenario, fmu_dir, loop=loop) as master:
        return {case.name: master.run_case(case) for case in scenario.cases()}


ROUNDING_RANGE = 1e-12
"""A signal whose range is below this is constant up to rounding (ImcController's e_M = y - G_D u with the model
equal to the plant: a range of 1e-20 in CS): its difference is compared absolutely (a span of 1 in its unit),
not divided by a range of rounding noise."""


def _worst(reference: dict, result: dict) -> dict[str, float]:
    """Signal -> max |difference| / range of the reference signal over every case (absolute for a signal
    constant up to rounding: :data:`ROUNDING_RANGE`)."""
    worst: dict[str, float] = {}
    for case, rows in reference.items():
        for column in rows.dtype.names[1:]:
            span = float(np.ptp(rows[column]))
            span = span if span > ROUNDING_RANGE else 1.0
            difference = float(np.max(np.abs(rows[column] - result[case][column]))) / span
            worst[column] = max(worst.get(column, 0.0), difference)
    return worst


def _shipped_scenarios() -> list[str]:
    names = []
    for path in sorted(SCENARIOS.glob("*.toml")):
        data = tomllib.loads(path.read_text())
        if "fra" not in data and "identify" not in data:
            names.append(path.stem)
    return names


def _me_solver(component: dict, step_size: float) -> dict:
    """RK4 at 1e-4 s; for TcpaLabPlant, whose CS step is RK4 itself (lab_plant.substeps sub-steps), not an
    exact ZOH, RK4 at its CS sub-step, where ME and CS are the same arithmetic (at 1e-4 against lab_ch3_3's
    one 1 ms sub-step the CS plant's own RK4 error shows: 4e-10 of y_true's range, 4.6e-9 of v's)."""
    if component["fmu"] != "TcpaLabPlant":
        return RK4
    params = lab_plant.params_from_preset(component["preset"])
    return {"method": "rk4", "step": step_size / lab_plant.substeps(params, step_size)}


@pytest.mark.parametrize("name", _shipped_scenarios())
def test_every_own_fmu_in_model_exchange_with_rk4_matches_its_co_simulation(native_fmu_dir, name):
    data = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    stop = min(2.0, float(data["stop_time"]))
    cs = _run(_scenario(name, stop, {}), native_fmu_dir)
    step = float(data["step_size"])
    me = _run(_scenario(name, stop, {c: _me_solver(table, step) for c, table in data["components"].items()}),
              native_fmu_dir)
    worst = _worst(cs, me)
    assert max(worst.values()) <= 1e-9, worst


@pytest.mark.parametrize("solver, bound", [({"method": "euler", "step": 1e-4}, 1e-2),
                                           ({"method": "cvode", "rtol": 1e-8}, 1e-3)])
def test_plant_in_model_exchange_with_euler_and_cvode_within_the_solver_error(native_fmu_dir, solver, bound):
    """ch3_2_step's plant through Euler (first order: measured 4e-3 of v's range over 20 s) and CVODE in the C loop
    (measured 4.2e-5 of controller.v's range over 2 s): bounds at those errors' order, against the exact-ZOH CS
    plant."""
    cs = _run(_scenario("ch3_2_step", 2.0, {}), native_fmu_dir)
    me = _run(_scenario("ch3_2_step", 2.0, {"plant": solver}), native_fmu_dir)
    worst = _worst(cs, me)
    assert 0.0 < max(worst.values()) <= bound, worst


def test_python_loop_is_the_oracle_of_the_c_loop_bit_for_bit(native_fmu_dir):
    me = {"reference": RK4, "controller": RK4, "plant": RK4}
    native = _run(_scenario("ch3_2_step", 0.5, me), native_fmu_dir, "native")
    python = _run(_scenario("ch3_2_step", 0.5, me), native_fmu_dir, "python")
    for case, rows in native.items():
        for column in rows.dtype.names:
            np.testing.assert_array_equal(rows[column], python[case][column], err_msg=f"{case} {column}")


def test_cvode_in_the_c_loop_runs_in_the_python_loop_with_one_warning(native_fmu_dir, caplog, monkeypatch):
    """Where FMPy's SUNDIALS 7 does not load for the C loop (simulated), CVODE runs in the Python loop."""
    from tcpa_fmi.orchestration import model_exchange

    monkeypatch.setattr(model_exchange, "load_sundials", lambda: (None, "no SUNDIALS here (simulated)"))
    scenario = _scenario("ch3_2_step", 0.2, {"plant": {"method": "cvode"}})
    with caplog.at_level(logging.WARNING):
        with Master(scenario, native_fmu_dir, loop="native") as master:
            assert master.loop == "python"
    assert len([r for r in caplog.records if "cvode" in r.getMessage()]) == 1


def _foreign_scenario(fmu: Path, tmp_path: Path, solver: dict, stop_time: float = 2.0):
    """ForeignPlant alone in ME, its voltage stepped 0 -> 10 V at 0.1 s by a scenario event (held from there).

    The voltage is set by an event, not by a connection from a Reference: Reference.r is in [%], voltage in [V],
    and a connection between different units is refused."""
    text = f"""
id = "foreign_me"
stop_time = {stop_time}
step_size = 0.001
record = ["plant.position"]
[[events]]
time = 0.1
set = {{ "plant.voltage" = 10.0 }}
[components.plant]
fmu = "{fmu}"
interface = "me"
solver = {{ method = "{solver['method']}"{', step = ' + repr(solver['step']) if 'step' in solver else ''} }}
"""
    path = tmp_path / "foreign_me.toml"
    path.write_text(text)
    return parse_scenario(path, tomllib.loads(text))


@pytest.mark.parametrize("loop", ["native", "python"])
def test_model_exchange_holds_the_inputs_over_a_communication_step(native_fmu_dir, foreign_fmus, tmp_path, loop):
    """ForeignPlant's position with its voltage held over each step equals the closed form of the held input."""
    rows = next(iter(_run(_foreign_scenario(foreign_fmus[2], tmp_path, RK4), native_fmu_dir, loop).values()))
    reference = held_response(rows["time"], [0.0, 0.1], [0.0, 10.0])
    assert np.max(np.abs(rows["plant.position"] - reference)) <= 1e-12 * np.ptp(reference)


@pytest.mark.parametrize("loop, method", [("native", "rk4"), ("python", "rk4"), ("python", "cvode")])
def test_state_event_lands_on_the_closed_form_crossing(native_fmu_dir, tmp_path, caplog, loop, method):
    """ForeignPlant's contact at 5 % (reached at about 1.7 s for 10 V): located within 1e-6 s, logged once."""
    fmu = build_foreign_fmu(tmp_path / "fmu", 2, contact_limit=5.0)
    solver = RK4 if method == "rk4" else {"method": "cvode"}
    with caplog.at_level(logging.INFO, logger="tcpa_fmi.orchestration.model_exchange"):
        rows = next(iter(_run(_foreign_scenario(fmu, tmp_path, solver), native_fmu_dir, loop).values()))
    times = [float(m.group(1)) for r in caplog.records
             if (m := re.search(r"state event at t = (\S+) s", r.getMessage()))]
    assert len(times) == 1, times
    assert abs(times[0] - crossing_time(5.0, 10.0, 0.1)) <= 1e-6
    assert rows["plant.position"][-1] > 5.0


def test_foreign_plant_in_model_exchange_replaces_tcpa_plant(native_fmu_dir, foreign_fmus):
    """ch3_2_step with ForeignPlant (ME, RK4 1e-4) for TcpaPlant (CS, exact ZOH): within 1e-9 of range."""
    def foreign(data):
        data["components"]["plant"] = {"fmu": str(foreign_fmus[2]), "interface": "me", "solver": RK4}
        data["connections"] = [["reference.r", "controller.r"], ["plant.position", "controller.y"],
                               ["controller.v", "plant.voltage"]]

    cs = _run(_scenario("ch3_2_step", 2.0, {}), native_fmu_dir)
    me = _run(_scenario("ch3_2_step", 2.0, {}, foreign), native_fmu_dir)
    for case, rows in cs.items():
        for column in ("controller.v", "reference.r"):
            span = np.ptp(rows[column]) or 1.0
            assert np.max(np.abs(rows[column] - me[case][column])) <= 1e-9 * span, (case, column)
        assert np.max(np.abs(rows["plant.y"] - me[case]["plant.position"])) <= 1e-9 * np.ptp(rows["plant.y"])


@pytest.mark.parametrize("solver, field", [({"method": "rk5"}, "solver.method"), ({"step": -1.0}, "solver.step"),
                                           ({"method": "rk4", "rtol": 1e-6}, "solver.rtol"),
                                           ({"order": 2}, "solver.order")])
def test_a_bad_solver_names_the_file_and_field(solver, field):
    with pytest.raises(ScenarioError, match=re.escape(f"components.plant.{field}")):
        _scenario("ch3_2_step", 1.0, {"plant": solver})


def test_a_solver_on_a_co_simulation_component_is_refused():
    def cs(data):
        data["components"]["plant"]["interface"] = "cs"
        data["components"]["plant"]["solver"] = RK4

    with pytest.raises(ScenarioError, match="components.plant.solver"):
        _scenario("ch3_2_step", 1.0, {}, cs)
