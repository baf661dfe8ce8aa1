"""Thesis-style figures of a scenario run (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tcpa_fmi.orchestration.plot_canvas import TextCache, attach_canvas, best_legend, new_figure  # noqa: E402
from tcpa_fmi.orchestration.names import inside  # noqa: E402
from tcpa_fmi.orchestration.results import atomic_path  # noqa: E402
from tcpa_fmi.orchestration.scenario import Case, Figure, Scenario  # noqa: E402


def _facets(figure: Figure, cases: list[Case]) -> dict[str, list[Case]]:
    if figure.facet is None:
        return {"": cases}
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(str(case.labels[figure.facet]), []).append(case)
    return groups


def _line_label(case: Case, facet: str | None) -> str:
    parts = [f"{k} {v}" for k, v in case.labels.items() if k != facet]
    return ", ".join(parts)


DPI = 110
"""Resolution of the PNGs [dots per inch]."""

PNG_COMPRESSION = 1
"""zlib level of the PNGs: lossless at any level; 1 encodes several times faster than Pillow's default 6."""

MAX_POINTS = 2000
"""Points per drawn line: a 1 ms run of 90 s has 90 001 samples, the 8-inch figure ~880 pixels."""


def save_png(fig, path: Path) -> Path:
    """Lay ``fig`` out (tight), write it to ``path`` as PNG at :data:`DPI` atomically and close it.

    The figure is drawn once: create it with ``dpi=DPI``, so tight_layout measures every text at the
    dpi savefig draws it at (matplotlib caches a text's layout per dpi). A figure on matplotlib's
    plain Agg canvas is drawn on a :class:`~tcpa_fmi.orchestration.plot_canvas.CachingCanvas` (the same pixels).
    """
    attach_canvas(fig)
    write_png(fig, path)
    plt.close(fig)
    return path


def write_png(fig, path: Path) -> Path:
    """Lay ``fig`` out (tight) and write it to ``path`` as PNG at :data:`DPI` atomically; leave it open."""
    fig.tight_layout()
    # tight_layout leaves a placeholder layout engine behind, for which savefig lays the figure out (every
    # text, the legends' best places) once more before it draws it: the axes are placed already
    fig.set_layout_engine(None)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png", pil_kwargs={"compress_level": PNG_COMPRESSION})
    return path


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Decimate a line for drawing without losing its extremes.

    The samples are split into ``max_points // 2`` buckets and each bucket contributes its minimum
    and its maximum, in time order, so an overshoot or a one-sample spike still shows at its height.

    Parameters
    ----------
    t, y : ndarray
        Time [s] and signal, same length.
    max_points : int
        At most this many points are returned.
    """
    n = len(t)
    buckets = max_points // 2
    if n <= max_points or buckets < 1:
        return t, y
    edges = np.linspace(0, n, buckets + 1).astype(int)
    starts, lengths = edges[:-1], np.diff(edges)
    if np.isnan(y).any():  # argmin/argmax pick a NaN; the bucket's first NaN, as bucket_extremes does
        index = bucket_extremes(y, edges)
    else:
        bucket = np.repeat(np.arange(buckets), lengths)
        lowest = np.flatnonzero(y == np.repeat(np.minimum.reduceat(y, starts), lengths))
        highest = np.flatnonzero(y == np.repeat(np.maximum.reduceat(y, starts), lengths))
        # the first sample of each bucket at its minimum (maximum), as numpy.argmin (argmax) picks it
        a, b = lowest[_firsts(bucket[lowest])], highest[_firsts(bucket[highest])]
        index = np.column_stack([np.minimum(a, b), np.maximum(a, b)]).ravel()
    return t[index], y[index]


def _firsts(sorted_labels: np.ndarray) -> np.ndarray:
    """Where each run of equal labels starts in a sorted array."""
    return np.flatnonzero(np.r_[True, sorted_labels[1:] != sorted_labels[:-1]])


def bucket_extremes(y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Indices of each bucket's minimum and maximum in time order, bucket by bucket (the reference of envelope)."""
    index = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        chunk = y[lo:hi]
        a, b = lo + int(np.argmin(chunk)), lo + int(np.argmax(chunk))
        index.extend((a, b) if a <= b else (b, a))
    return np.array(index)


def plot_scenario(scenario: Scenario, results: dict[str, np.ndarray], cases: list[Case], out_dir: Path) -> list[Path]:
    """Draw every figure of the scenario; return the PNG paths written.

    One PNG per figure and facet value (``<figure>_<facet value>.png``): a
    column of panels sharing the time axis, one colour per case, the line
    style per signal as the scenario gives it (reference dashed, u_c dotted).

    The facets of a figure whose lines carry the same labels and styles (the
    other labels of their cases are the same) are drawn on one figure: its
    lines get each facet's data, its axes their limits and layout anew, and
    the PNGs are those of a figure drawn afresh per facet.
    """
    written = []
    text = TextCache()  # the figures repeat their tick labels and legends: each laid out and rendered once
    for figure in scenario.figures:
        drawing = None
        for facet_value, group in _facets(figure, cases).items():
            curves = [[(results[case.name], signal) for case in group for signal in panel.signals]
                      for panel in figure.panels]
            styles = _line_styles(figure, group)
            if drawing is not None and drawing.styles == styles:
                drawing.redraw(curves)
            else:
                if drawing is not None:
                    plt.close(drawing.fig)
                drawing = _Drawing(figure, curves, styles, text)
            title = f"{scenario.id}: {figure.title or figure.name}"
            drawing.fig.suptitle(f"{title} — {figure.facet} {facet_value}" if figure.facet else title, fontsize=10)
            name = f"{figure.name}_{facet_value}.png" if figure.facet else f"{figure.name}.png"
            written.append(write_png(drawing.fig, inside(out_dir, out_dir / name)))
    return written


def _line_styles(figure: Figure, group: list[Case]) -> list[list[tuple[str, str, str | None]]]:
    """Per panel, each line's (linestyle, colour, legend label or None), in drawing order."""
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = []
    for panel in figure.panels:
        labelled = len(group) * len(panel.signals) <= 12
        lines = []
        for i, case in enumerate(group):
            for signal, style in zip(panel.signals, panel.styles):
                label = _line_label(case, figure.facet)
                label = f"{signal} ({label})" if label else signal
                lines.append((style, colours[i % len(colours)], label if labelled else None))
        styles.append(lines)
    return styles


class _Drawing:
    """A figure of panels whose lines can take another facet's data (:meth:`redraw`)."""

    def __init__(self, figure: Figure, curves, styles, text: TextCache):
        self.styles = styles
        self.fig, axes = new_figure(len(figure.panels), (8, 2.4 * len(figure.panels) + 0.6), DPI, text)
        self.axes = list(axes[:, 0])
        self.lines = []
        for ax, panel, panel_curves, panel_styles in zip(self.axes, figure.panels, curves, styles):
            self.lines.append([ax.plot(*envelope(result["time"], result[signal]), linestyle=style, color=colour,
                                       linewidth=1.0, label=label)[0]
                               for (result, signal), (style, colour, label) in zip(panel_curves, panel_styles)])
            ax.set_ylabel(panel.ylabel)
            ax.grid(True, alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                # inside the axes: it does not move tight_layout's margins, so the layout skips it (its
                # packing of every entry and its search for the best place, the costliest part)
                best_legend(ax, fontsize=6, ncol=2).set_in_layout(False)
        self.axes[-1].set_xlabel("time [s]")
        self.subplotpars = {name: getattr(self.fig.subplotpars, name)
                            for name in ("left", "bottom", "right", "top", "wspace", "hspace")}

    def redraw(self, curves) -> None:
        """Give the lines ``curves``' data, the axes their limits and the layout its first place again."""
        for ax, lines, panel_curves in zip(self.axes, self.lines, curves):
            for line, (result, signal) in zip(lines, panel_curves):
                line.set_data(*envelope(result["time"], result[signal]))
            ax.relim()
        for ax in self.axes:  # after every relim: the shared time axis spans all panels' data
            ax.autoscale_view()
        self.fig.subplots_adjust(**self.subplotpars)  # tight_layout starts where it did on a new figure
