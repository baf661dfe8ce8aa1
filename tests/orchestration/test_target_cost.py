"""Instructions per controller step on QEMU's emulated boards (``benchmarks/target_cost.py``), marked slow.

- the SysTick calibration under ``-icount shift=0`` is a whole 40 instructions per tick (25 MHz, 1 ns each);
- the counts order as the work does: on each board the ImcController (an order-5 discrete filter) costs more than
  the PiController; the M4F (doubles in software) costs at least 4x the M7 (double-precision FPU) per step;
- the mean lies between the smallest and the largest step, and every figure is a real, positive count.
"""

from __future__ import annotations

import pytest

from tests.orchestration.test_deploy import qemu_or_skip


@pytest.mark.slow
def test_instructions_per_step_order_as_the_work_on_both_boards():
    from tcpa_fmi.orchestration.deploy.cost import cost_table, measure

    qemu_or_skip()
    costs = {(n, t): measure(n, t) for n in ("PiController", "ImcController") for t in ("cortex-m7", "cortex-m4f")}
    for cost in costs.values():
        assert cost.resolution == 40, cost
        assert cost.steps >= 1000, cost
        assert 0 < cost.best <= cost.mean <= cost.worst, cost
        assert 0 < cost.stack < 16384 and 0 < cost.stack_init < 16384, cost
        assert 0.0 < cost.headroom() < 1.0, cost
    for t in ("cortex-m7", "cortex-m4f"):
        assert costs["ImcController", t].mean > costs["PiController", t].mean
    for n in ("PiController", "ImcController"):
        assert costs[n, "cortex-m4f"].mean > 4 * costs[n, "cortex-m7"].mean
    table = cost_table(list(costs.values()))
    assert table.count("\n") == 3 and "ImcController" in table
