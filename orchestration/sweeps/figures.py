"""Figures of a sweep (matplotlib, Agg backend): metric distributions per case, metric vs sampled value.

They read the columns of ``samples.parquet``; a scatter shows at most :data:`MAX_POINTS` runs of a case
(every k-th), a box every run."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tcpa_fmi.orchestration.names import inside  # noqa: E402
from tcpa_fmi.orchestration.results import atomic_path  # noqa: E402
from tcpa_fmi.orchestration.scenario import Case, Scenario  # noqa: E402
from tcpa_fmi.orchestration.sweeps.store import SampleColumns  # noqa: E402
from tcpa_fmi.orchestration.sweeps.sampling import Vary  # noqa: E402

MAX_LEGEND = 12
MAX_POINTS = 20000
"""Runs of a case a scatter shows at most (every k-th of them)."""


def _finite(columns: SampleColumns, case: str, y: np.ndarray, x: np.ndarray | None = None) -> tuple[np.ndarray,
                                                                                                    np.ndarray]:
    """(sampled value, metric) of the successful runs of ``case`` with both finite (``x`` None: zeros)."""
    mask = columns.succeeded(case)
    y = y[mask]
    x = x[mask] if x is not None else np.zeros_like(y)
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def _save(fig, folder: Path, name: str) -> Path:
    """Write ``fig`` as ``folder/name`` (a PNG inside ``folder``) and close it."""
    path = inside(folder, folder / name)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def plot_sweep(scenario: Scenario, cases: list[Case], varies: tuple[Vary, ...], samples: Path,
               folder: Path) -> list[Path]:
    """Write ``distribution_<metric>.png`` (one box per case) and ``<target>_vs_metrics.png`` of the runs in
    ``samples`` (``samples.parquet``); return the paths."""
    metrics = [m.name for m in scenario.metrics]
    names = [c.name for c in cases]
    columns = SampleColumns(samples, names)
    shown = [" ".join(str(v) for v in c.labels.values()) or c.name for c in cases]  # "PI-AW 6"
    written = []
    for metric in metrics:
        values = columns.column(metric)
        data = [_finite(columns, name, values)[1] for name in names]
        if not any(len(d) for d in data):
            continue
        width, rotated = max(5.0, 1.0 + 0.6 * len(names)), len(names) > 6
        fig, ax = plt.subplots(figsize=(width, 4.2))
        # fixed margins [inch] (a tight layout would draw the figure once more to measure its labels)
        fig.subplots_adjust(left=0.75 / width, right=1 - 0.15 / width, top=1 - 0.4 / 4.2,
                            bottom=(1.3 if rotated else 0.55) / 4.2)
        ax.boxplot(data, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(names) + 1), shown, rotation=30 if rotated else 0, ha="right"
                      if rotated else "center", fontsize=7)
        ax.set_ylabel(metric)
        ax.grid(True, axis="y", alpha=0.3)
        ax.set_xlabel(", ".join(scenario.axes) or "case")
        ax.set_title(f"{scenario.id}: {metric} over {max(len(d) for d in data)} samples", fontsize=10)
        written.append(_save(fig, folder, f"distribution_{metric}.png"))
    grid_columns = 2 if len(metrics) > 1 else 1
    grid_rows = math.ceil(len(metrics) / grid_columns)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for vary in varies:
        height = 2.4 * grid_rows + 0.6
        fig, axes = plt.subplots(grid_rows, grid_columns, squeeze=False, figsize=(9, height))
        gap = 0.7  # [inch] between rows: the x label above, the tick labels below
        axes_height = (height - 0.95 - gap * (grid_rows - 1)) / grid_rows
        fig.subplots_adjust(left=0.75 / 9, right=1 - 0.15 / 9, top=1 - 0.45 / height, bottom=0.5 / height,
                            wspace=0.3, hspace=gap / axes_height)
        drawn = columns.column(vary.target)
        for ax, metric in zip(axes.flat, metrics):
            values = columns.column(metric)
            for i, (name, label) in enumerate(zip(names, shown)):
                x, y = _finite(columns, name, values, drawn)
                every = max(1, math.ceil(len(x) / MAX_POINTS))
                x, y = x[::every], y[::every]
                ax.scatter(x, y, s=6, color=colours[i % len(colours)],
                           label=label if len(names) <= MAX_LEGEND else None)
            ax.set_xlabel(vary.target)
            ax.set_ylabel(metric)
            ax.grid(True, alpha=0.3)
        for ax in list(axes.flat)[len(metrics):]:
            ax.set_visible(False)
        if len(names) <= MAX_LEGEND:
            axes.flat[0].legend(fontsize=6, loc="best")
        fig.suptitle(f"{scenario.id}: metrics vs {vary.text}", fontsize=10)
        written.append(_save(fig, folder, f"{vary.target}_vs_metrics.png"))
    return written
