"""`design --controller imc` on a first- and a second-order plant: the native ImcController of that order."""

from __future__ import annotations

import numpy as np
import pytest

from tcpa_fmi.orchestration.controller_design import Targets, design
from tcpa_fmi.orchestration.controller_design.simulation import StepEvaluator
from tcpa_fmi.controllers import imc
from tests.fmus.test_imc_orders import _in_process


@pytest.mark.parametrize("plant_text, order", [
    ("[plant]\norder = 1\na0 = 0.6\nb0 = 0.35\n", 1),
    ("[plant]\norder = 2\na0 = 7.709\na1 = 12.49\nb0 = 3.19\n", 2),
], ids=["order-1", "order-2"])
def test_imc_design_of_lower_order_runs_on_the_native_fmu_as_in_python(design_fmus, tmp_path, plant_text, order):
    plant = tmp_path / "own.toml"
    plant.write_text(plant_text)
    result = design(plant, "imc", Targets(lam=0.4), fmu_dir=design_fmus, amplitudes=(1.0,))
    p = result.design.params
    assert (p["a2"], p["a1"] == 0.0) == (0.0, order == 1)
    params = imc.ImcParams(lam=p["lambda"], a0=p["a0"], a1=p["a1"], a2=p["a2"], b0=p["b0"])
    assert params.order == order
    with StepEvaluator(result.design, (1.0,), design_fmus) as ev:
        [(_, res)] = ev.responses(p)
    expected = _in_process(params, res.size, r=1.0, step_at=1000)
    assert np.max(np.abs(res["plant.y"] - expected[:, 0])) < 1e-9
    assert result.verification.rows[0]["steady_state_error"] < 1e-6
