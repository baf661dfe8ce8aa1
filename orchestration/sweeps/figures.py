"""Figures of a sweep (matplotlib, Agg backend): metric distributions per case, metric vs sampled value."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tcpa_fmi.orchestration.names import inside  # noqa: E402
from tcpa_fmi.orchestration.results import atomic_path  # noqa: E402
from tcpa_fmi.orchestration.scenario import Case, Scenario  # noqa: E402
from tcpa_fmi.orchestration.sweeps.sampling import Vary  # noqa: E402

MAX_LEGEND = 12


def _finite(rows: list[dict[str, Any]], case: str, metric: str, target: str | None = None):
    pairs = [(r["values"].get(target, math.nan) if target else 0.0, r["metrics"][metric]) for r in rows
             if r["case"] == case and not r["error"]]
    pairs = [(x, y) for x, y in pairs if math.isfinite(x) and math.isfinite(y)]
    return [x for x, _ in pairs], [y for _, y in pairs]


def _save(fig, folder: Path, name: str) -> Path:
    """Write ``fig`` as ``folder/name`` (a PNG inside ``folder``) and close it."""
    path = inside(folder, folder / name)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def plot_sweep(scenario: Scenario, cases: list[Case], varies: tuple[Vary, ...], rows: list[dict[str, Any]],
               folder: Path) -> list[Path]:
    """Write ``distribution_<metric>.png`` (one box per case) and ``<target>_vs_metrics.png``; return the paths."""
    metrics = [m.name for m in scenario.metrics]
    names = [c.name for c in cases]
    shown = [" ".join(str(v) for v in c.labels.values()) or c.name for c in cases]  # "PI-AW 6"
    written = []
    for metric in metrics:
        data = [_finite(rows, name, metric)[1] for name in names]
        if not any(data):
            continue
        fig, ax = plt.subplots(figsize=(max(5.0, 1.0 + 0.6 * len(names)), 4.2))
        ax.boxplot(data, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(names) + 1), shown, rotation=30 if len(names) > 6 else 0, ha="right"
                      if len(names) > 6 else "center", fontsize=7)
        ax.set_ylabel(metric)
        ax.grid(True, axis="y", alpha=0.3)
        ax.set_xlabel(", ".join(scenario.axes) or "case")
        ax.set_title(f"{scenario.id}: {metric} over {max(len(d) for d in data)} samples", fontsize=10)
        written.append(_save(fig, folder, f"distribution_{metric}.png"))
    columns = 2 if len(metrics) > 1 else 1
    grid_rows = math.ceil(len(metrics) / columns)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for vary in varies:
        fig, axes = plt.subplots(grid_rows, columns, squeeze=False, figsize=(9, 2.4 * grid_rows + 0.6))
        for ax, metric in zip(axes.flat, metrics):
            for i, (name, label) in enumerate(zip(names, shown)):
                x, y = _finite(rows, name, metric, vary.target)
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
