"""Identify a Hammerstein model from a pulse-response CSV: preset, fit ratio, comparison plot."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tcpa_fmi.orchestration.plots import DPI, envelope, save_png  # noqa: E402
from tcpa_fmi.identification.data import read_pulse_response  # noqa: E402
from tcpa_fmi.identification.fit import simulate  # noqa: E402
from tcpa_fmi.identification.n4sid import DEFAULT_DECIMATION, Identification, identify  # noqa: E402
from tcpa_fmi.identification.preset_file import write_plant_preset  # noqa: E402


@dataclass(frozen=True)
class IdentifyResult:
    """What ``tcpa-fmi identify`` produced."""

    identification: Identification
    preset: Path
    plot: Path


def identify_file(data_path: Path, order: int, preset_path: Path, plot_path: Path,
                  columns: Mapping[str, str] | None = None, decimation: int = DEFAULT_DECIMATION) -> IdentifyResult:
    """Identify G of order ``order`` from ``data_path``; write the preset and the plot.

    ``decimation`` is that of the N4SID step (see :func:`tcpa_fmi.identification.n4sid.identify`).

    The data is read and checked first (``IdentificationDataError`` names the
    row or column), the model identified second, and only then are files
    written, each atomically: bad input writes nothing.
    """
    data = read_pulse_response(data_path, columns)
    result = identify(data, order, decimation=decimation, numerator_degree=0)
    y_hat = simulate(result.params, data.time, data.v)
    fig, (ax_y, ax_v) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), dpi=DPI)
    ax_y.plot(*envelope(data.time, data.y), linewidth=0.8, label="measured y")
    ax_y.plot(*envelope(data.time, y_hat), linewidth=1.0, linestyle="--", label=f"model, fit {result.fit_pct:.2f} %")
    ax_y.set_ylabel("displacement y [%]")
    ax_y.legend(fontsize=8)
    ax_y.grid(True, alpha=0.3)
    ax_v.plot(*envelope(data.time, data.v), linewidth=0.8)
    ax_v.set_ylabel("voltage v [V]")
    ax_v.set_xlabel("time [s]")
    ax_v.grid(True, alpha=0.3)
    fig.suptitle(f"{Path(data_path).name}: identified order-{order} Hammerstein model ({result.method})", fontsize=10)
    plot_path.parent.mkdir(parents=True, exist_ok=True)
    save_png(fig, plot_path)
    preset_path.parent.mkdir(parents=True, exist_ok=True)
    write_plant_preset(preset_path, result.params, result.fit_pct, data_path, result.method, result.n4sid_problem)
    return IdentifyResult(result, preset_path, plot_path)


def identify_scenario_run(run):
    """Identify G as the scenario's ``[identify]`` table says; return the run with fit claims and figure.

    Parameters
    ----------
    run : tcpa_fmi.orchestration.runner.ScenarioRun
        A run of an open-loop scenario with an ``identify`` specification.
    """
    from dataclasses import replace

    from tcpa_fmi.orchestration.claims import ClaimResult
    from tcpa_fmi.orchestration.scenario import Claim

    spec = run.scenario.identify
    order = spec.order
    data = run.out_dir / f"{run.entries[0]['case']}.csv"
    result = identify_file(data, order, run.out_dir / "identified.preset.toml", run.out_dir / "identified_fit.png",
                           {"v": spec.v, "y": spec.y})
    fit = result.identification.fit_pct
    p = result.identification.params
    model = f"G = {p.b0:.5g}/(s + {p.a0:.5g})" if order == 1 else f"order {order}"
    claims = [
        ClaimResult(Claim("Identifying the bench gives a fit ratio of the thesis's order (85.17 %, section 3.3.2): "
                          "between 80 and 97 %, not 100 %", "fit_pct", "above", bound=80.0),
                    f"{fit:.2f} % ({model}) vs bound 80", fit > 80.0),
        ClaimResult(Claim("Identifying the bench gives a fit ratio of the thesis's order (85.17 %, section 3.3.2): "
                          "between 80 and 97 %, not 100 %", "fit_pct", "below", bound=97.0),
                    f"{fit:.2f} % vs bound 97", fit < 97.0),
    ]
    entries = run.entries + [{"case": "identified", "metrics": {"fit_pct": fit, "a0": p.a0, "b0": p.b0}}]
    return replace(run, claims=run.claims + claims, figures=run.figures + [result.plot], entries=entries)
