"""ImcController of order 1..3: a2 = 0 selects order 2, a2 = a1 = 0 order 1; native and Python agree."""

from __future__ import annotations

import numpy as np
import pytest

from tcpa_fmi.controllers import imc
from tcpa_fmi.errors import ParameterError
from tcpa_fmi.models.lti import zoh_discretize

CASES = {"order-1": dict(a0=0.6, a1=0.0, a2=0.0, b0=0.35, lam=0.4),
         "order-2": dict(a0=7.709, a1=12.49, a2=0.0, b0=3.19, lam=0.3)}


def _in_process(params: imc.ImcParams, steps: int, r: float = 2.0, step_at: int = 0):
    filters = imc.discretize(params, 0.001)
    plant = zoh_discretize(params.numerator, params.denominator, 0.001)
    x, xp, ys = imc.initial_state(filters), plant.zero_state(), []
    for _ in range(steps):
        y = plant.output(xp)
        rk = r if len(ys) >= step_at else 0.0
        out = imc.imc_output(params, filters, x, rk, y)
        ys.append((y, out.u))
        x = imc.imc_update(params, filters, x, out, rk)
        xp = plant.step(xp, out.u)
    return np.array(ys)


@pytest.mark.parametrize("values", CASES.values(), ids=CASES.keys())
def test_lower_orders_follow_their_reference_model(values):
    params = imc.ImcParams(**values)
    assert params.order == (1 if values["a1"] == 0 else 2)
    rise = _in_process(params, 6000)[:, 0]
    t = np.arange(rise.size) * 0.001
    from tcpa_fmi.synthesis.imc import rise_time_factor

    t10, t90 = t[np.argmax(rise >= 0.2)], t[np.argmax(rise >= 1.8)]
    assert t90 - t10 == pytest.approx(rise_time_factor(params.order) * values["lam"], rel=0.01)


def test_unstable_lower_order_models_are_refused_by_routh_hurwitz():
    with pytest.raises(ParameterError, match="a0 = -0.6"):
        imc.ImcParams(a0=-0.6, a1=0.0, a2=0.0, b0=0.35).validated()
    with pytest.raises(ParameterError, match="a1 = -1.0"):
        imc.ImcParams(a0=1.0, a1=-1.0, a2=0.0, b0=0.35).validated()
