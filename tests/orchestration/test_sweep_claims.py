"""A sweep's claim counts (orchestration/sweeps/summary.py) are those of evaluating each claim on each sample.

The counts come from the parts' columns, every sample at once; the reference is
:func:`~tcpa_fmi.orchestration.claims.evaluate_claim` run sample by sample on
the sample's cases, as ``tcpa-fmi run`` evaluates a run.  The metrics are drawn
around each claim's bound (and the trends' and ratios' edges), with NaNs, zeros
and failed runs among them.
"""

from __future__ import annotations

import numpy as np
import pytest

from tcpa_fmi.orchestration.claims import evaluate_claim
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.sweeps.execution import Batch
from tcpa_fmi.orchestration.sweeps.store import Layout, table_rows
from tcpa_fmi.orchestration.sweeps.summary import ClaimCounts, needed_cases

SAMPLES = 400


def drawn_part(scenario, rng: np.random.Generator):
    """A part of a sweep of every case of ``scenario``: metrics near 1 (claims' bounds scaled to match),
    a few NaN, zero and failed runs."""
    cases = scenario.cases()
    layout = Layout.of(scenario, cases, ())
    n = SAMPLES * len(cases)
    metrics = rng.choice([0.0, 0.5, 0.9, 1.0, 1.1, 2.0, 20.0], size=(n, len(layout.metrics)))
    metrics[rng.random(metrics.shape) < 0.02] = np.nan
    errors = {int(k): "step failed" for k in np.flatnonzero(rng.random(n) < 0.03)}
    metrics[list(errors)] = np.nan
    batch = Batch(0, np.arange(SAMPLES, dtype=np.int64), np.arange(SAMPLES, dtype=np.uint64), np.zeros((SAMPLES, 0)),
                  np.zeros((SAMPLES, len(cases), 0)), (), tuple(c.name for c in cases))
    return layout, layout.table(batch, metrics, errors)


def counted_sample_by_sample(scenario, rows) -> list[tuple[int, int]]:
    """(holds, evaluated) of each claim: evaluate_claim on each sample's entries of the cases it needs."""
    by_sample: dict[int, dict] = {}
    for row in rows:
        by_sample.setdefault(row["sample"], {})[row["case"]] = row
    counts = []
    for claim in scenario.claims:
        holds = evaluated = 0
        needed = needed_cases(claim, scenario.cases())
        for sample in by_sample.values():
            if any(sample[name]["error"] for name in needed):
                continue
            entries = [{"case": name, **sample[name]["labels"], "metrics": sample[name]["metrics"]} for name in needed]
            agrees = evaluate_claim(claim, entries).agrees
            if agrees is not None:
                evaluated += 1
                holds += agrees
        counts.append((holds, evaluated))
    return counts


@pytest.mark.parametrize("scenario_id", ["ch3_2_step", "ch3_4_step_lab", "ch3_4_sine", "ch4_3_arm", "ch3_4_lambda"])
def test_claim_counts_of_a_part_equal_evaluating_each_sample(scenario_id):
    scenario = load_scenario(scenario_id)
    scenario = type(scenario)(**{**scenario.__dict__, "claims": tuple(
        type(c)(**{**c.__dict__, "bound": None if c.bound is None else 1.0 if c.check in ("below", "above")
                   else 2.0}) for c in scenario.claims)})
    layout, table = drawn_part(scenario, np.random.default_rng(7))
    rows = list(table_rows(table, layout))
    expected = counted_sample_by_sample(scenario, rows)

    from_table, from_rows = ClaimCounts(scenario, scenario.cases()), ClaimCounts(scenario, scenario.cases())
    from_table.add_table(table)
    from_rows.add(rows)
    for counts in (from_table, from_rows):
        assert [(e["holds"], e["evaluated"]) for e in counts.result()] == expected
    assert any(0 < holds < evaluated for holds, evaluated in expected)  # the draw tests both outcomes
