"""Error messages show plain numbers: no NumPy repr such as ``np.float64(1.0)`` reaches a user.

Since NumPy 2, ``repr(np.float64(1.0))`` is ``np.float64(1.0)``; every value below is a NumPy
scalar, as it is when it comes out of a computation rather than a TOML file.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tcpa_fmi.orchestration.errors import ScenarioError, SimulationError, plain
from tcpa_fmi.orchestration.libcosim_check import _override
from tcpa_fmi.orchestration.scenario import parse_scenario
from tcpa_fmi.synthesis.imc import design_imc
from tcpa_fmi.synthesis.pole_placement import OpenLoopModel, reference_model
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.signals import ReferenceParams

SCENARIO = {
    "id": "numpy_values",
    "stop_time": np.float64(2.0),
    "components": {"plant": {"fmu": "TcpaPlant"}},
}


def malformed_scenario_value():
    parse_scenario(Path("numpy_values.toml"), {**SCENARIO, "step_size": np.float64(-0.001)})


def malformed_scenario_list():
    parse_scenario(Path("numpy_values.toml"), {**SCENARIO, "metrics": {
        "output": "plant.y", "reference": "plant.y", "window": [np.float64(0.0), np.float64(5.0)]}})


def rejected_libcosim_override():
    types = SimpleNamespace(REAL=SimpleNamespace(value=0), INTEGER=SimpleNamespace(value=1),
                            BOOLEAN=SimpleNamespace(value=2), STRING=SimpleNamespace(value=3))
    rejects = lambda *args: False  # noqa: E731
    manipulator = SimpleNamespace(slave_real_values=rejects, slave_integer_values=rejects,
                                  slave_boolean_values=rejects, slave_string_values=rejects)
    lookup = lambda key: (0, SimpleNamespace(type=0, reference=1))  # noqa: E731
    _override(manipulator, lookup, {"plant.a0": np.float64(0.3248)}, types)


def invalid_reference_signal():
    ReferenceParams(kind="pulse", period=np.float64(-1.0), duty=np.float64(1.5)).validated()


def invalid_imc_filter():
    design_imc((1.0,), (1.0, 1.0), np.float64(-0.5))


def invalid_open_loop_model():
    raise ParameterError(OpenLoopModel(b0=np.float64(np.nan)).problems())


def invalid_reference_model():
    reference_model(np.float64(-2.0))


CASES = [
    (malformed_scenario_value, ScenarioError, "step_size = -0.001"),
    (malformed_scenario_list, ScenarioError, "window = [0.0, 5.0]"),
    (rejected_libcosim_override, SimulationError, "plant.a0 = 0.3248"),
    (invalid_reference_signal, ParameterError, "period = -1.0 must be > 0; duty = 1.5"),
    (invalid_imc_filter, ParameterError, "lambda = -0.5"),
    (invalid_open_loop_model, ParameterError, "b0 = nan"),
    (invalid_reference_model, ParameterError, "Ts_r = -2.0"),
]


@pytest.mark.parametrize("provoke, error, shown", CASES, ids=[c[0].__name__ for c in CASES])
def test_error_message_shows_numpy_values_as_plain_numbers(provoke, error, shown):
    with pytest.raises(error) as raised:
        provoke()
    message = str(raised.value)
    assert "np." not in message
    assert shown in message


def test_plain_converts_numpy_scalars_and_arrays_inside_containers():
    value = {"a": [np.float64(1.5), (np.int64(2), "x")], "b": np.array([1.0, 2.0]), "c": np.bool_(True)}
    assert repr(plain(value)) == "{'a': [1.5, (2, 'x')], 'b': [1.0, 2.0], 'c': True}"
    assert plain("text") == "text" and plain(None) is None
