"""Thesis-style figures of a scenario run (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestration.results import atomic_path  # noqa: E402
from orchestration.scenario import Case, Figure, Scenario  # noqa: E402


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


MAX_POINTS = 2000
"""Points per drawn line: a 1 ms run of 90 s has 90 001 samples, the 8-inch figure ~880 pixels."""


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
    index = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        chunk = y[lo:hi]
        a, b = lo + int(np.argmin(chunk)), lo + int(np.argmax(chunk))
        index.extend((a, b) if a <= b else (b, a))
    index = np.array(index)
    return t[index], y[index]


def plot_scenario(scenario: Scenario, results: dict[str, np.ndarray], cases: list[Case], out_dir: Path) -> list[Path]:
    """Draw every figure of the scenario; return the PNG paths written.

    One PNG per figure and facet value (``<figure>_<facet value>.png``): a
    column of panels sharing the time axis, one colour per case, the line
    style per signal as the scenario gives it (reference dashed, u_c dotted).
    """
    written = []
    for figure in scenario.figures:
        for facet_value, group in _facets(figure, cases).items():
            fig, axes = plt.subplots(len(figure.panels), 1, sharex=True, squeeze=False,
                                     figsize=(8, 2.4 * len(figure.panels) + 0.6))
            colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
            for ax, panel in zip(axes[:, 0], figure.panels):
                for i, case in enumerate(group):
                    result = results[case.name]
                    for signal, style in zip(panel.signals, panel.styles):
                        label = _line_label(case, figure.facet)
                        label = f"{signal} ({label})" if label else signal
                        ax.plot(*envelope(result["time"], result[signal]), linestyle=style,
                                color=colours[i % len(colours)],
                                linewidth=1.0, label=label if len(group) * len(panel.signals) <= 12 else None)
                ax.set_ylabel(panel.ylabel)
                ax.grid(True, alpha=0.3)
                if ax.get_legend_handles_labels()[0]:
                    ax.legend(fontsize=6, ncol=2, loc="best")
            axes[-1, 0].set_xlabel("time [s]")
            title = f"{scenario.id}: {figure.title or figure.name}"
            fig.suptitle(f"{title} — {figure.facet} {facet_value}" if figure.facet else title, fontsize=10)
            fig.tight_layout()
            name = f"{figure.name}_{facet_value}.png" if figure.facet else f"{figure.name}.png"
            path = out_dir / name
            with atomic_path(path) as tmp:
                fig.savefig(tmp, dpi=110, format="png")
            plt.close(fig)
            written.append(path)
    return written
