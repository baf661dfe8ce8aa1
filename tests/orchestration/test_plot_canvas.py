"""The caching Agg canvas and the fast "best" legend draw the pixels matplotlib's own draw."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tcpa_fmi.orchestration.plot_canvas import FAST_LEGEND, FAST_TEXT, CachingCanvas, TextCache, best_legend, find_best_position


def _figure(seed: int) -> Figure:
    """Lines, a NaN gap, tick labels, rotated and mathtext labels, a 6-pt legend: the texts of a result figure."""
    rng = np.random.default_rng(seed)
    fig = Figure(figsize=(6, 4), dpi=110)
    FigureCanvasAgg(fig)
    ax_top, ax_bottom = fig.subplots(2, 1, sharex=True)
    t = np.linspace(0.0, 20.0, 1500)
    for k in range(6):
        y = np.cumsum(rng.standard_normal(t.size)) * (k + 1)
        y[700:720] = np.nan
        ax_top.plot(t, y, linestyle="-" if k % 2 else "--", label=f"plant.y (amplitude {k + 1})")
    ax_bottom.plot(t, np.sin(t) * 10 ** seed, label=r"$u_c$ [V$^2$]")
    ax_top.set_ylabel("displacement y [%]")
    ax_bottom.set_ylabel(r"$\theta$ [rad]")
    ax_bottom.set_xlabel("time [s]")
    ax_top.legend(fontsize=6, ncol=2, loc="best")
    ax_bottom.legend(fontsize=8, loc="best")
    ax_bottom.text(3.3, 0.0, "rotated", rotation=33.0)
    fig.suptitle(f"figure {seed} — facet", fontsize=10)
    fig.tight_layout()
    return fig


def _pixels(fig: Figure) -> np.ndarray:
    fig.canvas.draw()
    return np.array(fig.canvas.buffer_rgba())


@pytest.mark.skipif(not FAST_TEXT, reason="this matplotlib renders a string in C, not glyph by glyph")
def test_caching_canvas_draws_the_pixels_of_the_agg_canvas_also_from_its_cache():
    cache = TextCache()
    for seed in (0, 1, 2):
        plain = _pixels(_figure(seed))
        fig = _figure(seed)
        CachingCanvas(fig, cache)
        assert np.array_equal(_pixels(fig), plain)
        assert np.array_equal(_pixels(fig), plain)  # every glyph from the cache now
    assert cache.glyphs and cache.layouts


@pytest.mark.skipif(not FAST_TEXT, reason="this matplotlib renders a string in C, not glyph by glyph")
def test_a_full_text_cache_is_emptied_and_refilled():
    cache = TextCache(max_entries=50)
    plain = _pixels(_figure(3))
    fig = _figure(3)
    CachingCanvas(fig, cache)
    assert np.array_equal(_pixels(fig), plain)
    assert 0 < len(cache.glyphs) <= 50 and 0 < len(cache.layouts) <= 50


@pytest.mark.skipif(not FAST_LEGEND, reason="this matplotlib places a best legend otherwise")
@pytest.mark.parametrize("seed", range(6))
def test_best_legend_goes_where_matplotlib_puts_it(seed):
    rng = np.random.default_rng(seed)
    fig = Figure(figsize=(8, 2.4), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    t = np.linspace(0.0, 1.0, 800)
    for k in range(rng.integers(1, 8)):
        y = rng.uniform(-1, 1) + np.cumsum(rng.standard_normal(t.size)) / 30
        y[rng.integers(0, t.size, 5)] = np.nan
        ax.plot(t, y, label=f"line {k}")
    ax.bar([0.2, 0.5], [rng.uniform(-1, 1), rng.uniform(-1, 1)], width=0.05)
    ax.scatter(rng.random(20), rng.uniform(-1, 1, 20))
    legend = best_legend(ax, fontsize=6, ncol=2)
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    box = legend.get_window_extent(renderer)
    expected = type(legend)._find_best_position(legend, box.width, box.height, renderer)
    assert find_best_position(legend, box.width, box.height, renderer) == expected
    assert legend._find_best_position(box.width, box.height, renderer) == expected
