"""Figures draw decimated lines that keep every extreme."""

from __future__ import annotations

import numpy as np
import pytest

from tcpa_fmi.orchestration.plots import DPI, MAX_POINTS, bucket_extremes, envelope, save_png


def test_envelope_keeps_the_extremes_of_a_long_line_in_time_order():
    t = np.arange(90_001) * 0.001
    y = np.sin(t)
    y[45_123] = 7.0   # a one-sample spike
    y[60_000] = -3.0
    td, yd = envelope(t, y)
    assert len(td) <= MAX_POINTS
    assert yd.max() == 7.0 and yd.min() == -3.0
    assert td[np.argmax(yd)] == t[45_123]
    assert np.all(np.diff(td) >= 0)


def test_envelope_leaves_a_short_line_alone():
    t = np.linspace(0.0, 1.0, 101)
    td, yd = envelope(t, t ** 2)
    assert td is t and np.array_equal(yd, t ** 2)


def _lines():
    rng = np.random.default_rng(7)
    n = 20_001
    walk = np.cumsum(rng.standard_normal(n))
    plateaus = np.round(rng.standard_normal(n))  # many equal values: the first of a bucket's ties is kept
    gaps = np.where(rng.random(n) < 0.01, np.nan, walk)
    return {"random walk": walk, "plateaus": plateaus, "constant": np.zeros(n), "with NaN": gaps,
            "odd length": walk[:12_345]}


@pytest.mark.parametrize("name", list(_lines()))
def test_envelope_picks_the_samples_of_the_bucket_by_bucket_argmin_and_argmax(name):
    y = _lines()[name]
    t = np.arange(len(y)) * 0.001
    edges = np.linspace(0, len(y), MAX_POINTS // 2 + 1).astype(int)
    index = bucket_extremes(y, edges)
    td, yd = envelope(t, y)
    assert np.array_equal(td, t[index])
    assert np.array_equal(yd, y[index], equal_nan=True)


def test_save_png_lays_the_figure_out_once(tmp_path, monkeypatch):
    """tight_layout's placeholder layout engine is removed: savefig draws without laying the figure out again."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(dpi=DPI)
    ax.plot([0, 1], [0, 1], label="y")
    ax.legend()
    draws = []
    original = type(fig).draw
    monkeypatch.setattr(type(fig), "draw", lambda self, renderer: (draws.append(1), original(self, renderer))[1])
    save_png(fig, tmp_path / "one.png")
    assert (tmp_path / "one.png").read_bytes().startswith(b"\x89PNG")
    assert len(draws) == 1


def _step_results(scenario, cases):
    """Results of ch3_2_step's signals, each case's range its own (the facets' tick labels differ)."""
    names = ["time", "plant.y", "reference.r", "controller.v", "controller.u", "controller.u_c"]
    t = np.linspace(0.0, scenario.stop_time, 5001)
    results = {}
    for k, case in enumerate(cases):
        result = np.empty(t.size, dtype=[(name, float) for name in names])
        result["time"] = t
        for j, name in enumerate(names[1:]):
            result[name] = (k + 1) * (j + 1) * (1 - np.exp(-t / (1 + j))) * (1 + 0.1 * np.sin(7 * t + k))
        results[case.name] = result
    return results


def test_facets_drawn_on_one_figure_are_the_pngs_of_figures_drawn_afresh(tmp_path):
    from PIL import Image

    from tcpa_fmi.orchestration.plots import plot_scenario
    from tcpa_fmi.orchestration.scenario import load_scenario

    scenario = load_scenario("ch3_2_step")
    cases = scenario.cases()
    results = _step_results(scenario, cases)
    together = plot_scenario(scenario, results, cases, tmp_path / "together")
    facet = scenario.figures[0].facet
    alone = [path for value in dict.fromkeys(str(c.labels[facet]) for c in cases)
             for path in plot_scenario(scenario, results, [c for c in cases if str(c.labels[facet]) == value],
                                       tmp_path / "alone")]
    assert [p.name for p in together] == [p.name for p in alone] and len(together) == 3
    for a, b in zip(together, alone):
        assert np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b))), a.name


def test_a_facet_with_other_lines_gets_a_figure_of_its_own(tmp_path):
    from PIL import Image

    from tcpa_fmi.orchestration.plots import plot_scenario
    from tcpa_fmi.orchestration.scenario import load_scenario

    scenario = load_scenario("ch3_2_step")
    cases = scenario.cases()[:-1]  # the last facet lacks a case: fewer lines, other labels
    results = _step_results(scenario, cases)
    together = plot_scenario(scenario, results, cases, tmp_path / "together")
    last = [c for c in cases if c.labels["controller"] == cases[-1].labels["controller"]]
    alone = plot_scenario(scenario, results, last, tmp_path / "alone")
    assert together[-1].name == alone[0].name
    assert np.array_equal(np.asarray(Image.open(together[-1])), np.asarray(Image.open(alone[0])))
