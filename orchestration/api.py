"""The Python front door: run a scenario, sweep it, design a controller, identify a plant, find or build an FMU.

Each function is the matching ``tcpa-fmi`` command without the terminal: the same internals
(:mod:`tcpa_fmi.orchestration.runner`, :mod:`tcpa_fmi.orchestration.sweeps`, :mod:`tcpa_fmi.orchestration.controller_design.api`,
:mod:`tcpa_fmi.orchestration.identification_run`, :func:`tcpa_fmi.orchestration.cli.build.build_all`) and the same
exceptions with the same messages (:class:`~tcpa_fmi.orchestration.errors.ScenarioError` and its
:class:`~tcpa_fmi.orchestration.errors.OverrideError` for bad input, :class:`~tcpa_fmi.orchestration.errors.MissingFmuError`,
:class:`~tcpa_fmi.orchestration.errors.SimulationError` for a failed FMU call, ...).

Results are what FMPy users expect: :func:`run` returns, per case, the NumPy structured array
:func:`fmpy.simulate_fmu` returns (a ``time`` field [s] and one ``component.variable`` field per
recorded signal, in the variable's unit), the same numbers ``tcpa-fmi run`` writes to its CSVs.

FMUs come from :func:`tcpa_fmi.locations.default_fmu_dir` (a checkout's ``fmus/build``, an installed
wheel's per-user cache, or ``$TCPA_FMI_FMU_DIR``) unless ``fmu_dir`` is given; from the default folder,
missing FMUs are built on first use.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

if TYPE_CHECKING:
    import numpy as np

    from tcpa_fmi.orchestration.claims import ClaimResult
    from tcpa_fmi.orchestration.controller_design.api import DesignResult
    from tcpa_fmi.orchestration.identification_run import IdentifyResult
    from tcpa_fmi.orchestration.scenario import Scenario
    from tcpa_fmi.orchestration.sweeps import SweepResult

logger = logging.getLogger(__name__)

FLAVORS = ("native", "python")


@dataclass(frozen=True)
class RunResult:
    """What :func:`run` produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario as run (``set=`` and ``presets=`` applied to its relative events).
    results : dict of str to numpy.ndarray
        Case name -> structured array with ``time`` [s] and ``component.variable`` fields, as
        :func:`fmpy.simulate_fmu` returns.
    metrics : dict of str to dict
        Case name -> the case's metrics (overshoot [%], RMSE [%], rise and settling time [s], ...),
        as in ``metrics.json``.
    claims : list of ClaimResult
        The scenario's thesis claims evaluated on these cases.
    out_dir : Path or None
        ``<out>/<scenario id>`` if ``out`` was given, else None (nothing written).
    files : list of Path
        Everything written: case CSVs, ``metrics.json``, figures, ``report.md`` (empty without ``out``).
    """

    scenario: Scenario
    results: dict[str, np.ndarray] = field(repr=False)
    metrics: dict[str, dict[str, float]]
    claims: list[ClaimResult]
    out_dir: Path | None = None
    files: list[Path] = field(default_factory=list)


def _scenario(scenario: str | Path | Scenario) -> Scenario:
    from tcpa_fmi.orchestration.scenario import Scenario, load_scenario

    return scenario if isinstance(scenario, Scenario) else load_scenario(str(scenario))


def _flavor_dir(fmu_dir: Path | None, flavor: str) -> Path:
    from tcpa_fmi.fmu.build import flavor_dir
    from tcpa_fmi.locations import default_fmu_dir

    if flavor not in FLAVORS:
        raise ValueError(f"flavor = {flavor!r}: must be one of {', '.join(FLAVORS)}")
    return flavor_dir(Path(fmu_dir) if fmu_dir is not None else default_fmu_dir(), flavor)


def _ensure_built(scenario: Scenario, flavor: str, fmu_dir: Path | None) -> Path:
    """The FMU folder of ``flavor``; from the default build folder, the scenario's missing FMUs are built first."""
    if fmu_dir is None:
        for name in sorted({c.fmu for c in scenario.components.values()}):
            fmu_path(name, 2, flavor)
    return _flavor_dir(fmu_dir, flavor)


def run(scenario: str | Path | Scenario, *, cases: Sequence[str] | None = None,
        set: Mapping[str, Any] | None = None, presets: Mapping[str, str | Path] | None = None,
        flavor: str = "native", out: str | Path | None = None, fmu_dir: str | Path | None = None,
        loop: str = "native") -> RunResult:
    """Co-simulate a scenario's cases with FMPy, as ``tcpa-fmi run`` does.

    Parameters
    ----------
    scenario : str, Path or Scenario
        Scenario id (see ``tcpa-fmi list``), path of a scenario ``.toml``, or a loaded scenario.
    cases : sequence of str, optional
        Case names to run (default: every case of the scenario).
    set : mapping, optional
        ``"component.variable" -> value`` over presets, scenario and case values (``--set``), in the
        variable's unit, e.g. ``{"controller.Kp": 40.0}`` (Kp [V/%]).
    presets : mapping, optional
        ``component -> preset name or .toml`` (``--preset``), e.g. ``{"plant": "lab_ch3_2"}``.
    flavor : {"native", "python"}
        The FMUs: native C or pythonfmu.
    out : str or Path, optional
        Results root: writes ``out/<id>/<case>.csv``, ``metrics.json``, figures and ``out/report.md``
        as the CLI does.  Default: nothing is written.
    fmu_dir : str or Path, optional
        Build folder (native FMUs in it, pythonfmu ones in its ``python/``); default
        :func:`tcpa_fmi.locations.default_fmu_dir`, whose missing FMUs are built first.
    loop : {"native", "python"}
        The master's loop: compiled C or the Python reference (bit-identical results).

    Returns
    -------
    RunResult

    Raises
    ------
    ScenarioError
        Unknown scenario, case, component or variable; ``OverrideError`` (a ScenarioError) for a
        ``set`` value the variable's type cannot take; an FRA scenario (run it with ``tcpa-fmi run``).
    MissingFmuError
        An FMU is missing from an explicit ``fmu_dir``.
    SimulationError
        An FMU call failed.
    """
    from tcpa_fmi.orchestration.errors import ScenarioError
    from tcpa_fmi.orchestration.report import write_report
    from tcpa_fmi.orchestration.runner import run_scenario
    from tcpa_fmi.orchestration.scenario import resolve_scaled_events

    loaded = _scenario(scenario)
    if loaded.fra is not None:
        raise ScenarioError(loaded.path, "fra", loaded.id, "a frequency response analysis is not a time-domain run: "
                                                           "run it with `tcpa-fmi run`")
    overrides, chosen = dict(set or {}), {k: str(v) for k, v in (presets or {}).items()}
    loaded = resolve_scaled_events(loaded, chosen, overrides)
    _warn_mismatch(loaded, chosen, overrides)
    folder = _ensure_built(loaded, flavor, None if fmu_dir is None else Path(fmu_dir))
    if out is None:
        done = run_scenario(loaded, folder, None, overrides, chosen, loop=loop, cases=cases, keep_results=True)
        files = []
    else:
        done = run_with_identification_of(loaded, folder, Path(out), overrides, chosen, loop, cases)
        report = write_report([done], Path(out))
        files = sorted(done.out_dir.glob("*.csv")) + [done.out_dir / "metrics.json", *done.figures, report]
    metrics = {e["case"]: e["metrics"] for e in done.entries}
    return RunResult(loaded, done.results, metrics, done.claims, done.out_dir, files)


def _warn_mismatch(scenario: Scenario, presets: dict[str, str], overrides: dict[str, Any]) -> None:
    """Log one warning per controller designed for another plant (the CLI prints them)."""
    from tcpa_fmi.orchestration.controller_design.mismatch import mismatch_warnings

    for text in mismatch_warnings(scenario, presets, overrides):
        logger.warning("%s", text)


def run_with_identification_of(scenario, folder, out, overrides, presets, loop, cases):
    """The CLI's run (CSVs, figures, the scenario's ``[identify]``), keeping the result arrays."""
    from dataclasses import replace

    from tcpa_fmi.orchestration.identification_run import identify_scenario_run
    from tcpa_fmi.orchestration.runner import run_scenario

    done = run_scenario(scenario, folder, out, overrides, presets, loop=loop, cases=cases, keep_results=True)
    if scenario.identify is None:
        return done
    return replace(identify_scenario_run(done), results=done.results)


def sweep(scenario: str | Path | Scenario, vary: Sequence[str], samples: int, *, seed: int = 0,
          cases: Sequence[str] = (), set: Mapping[str, Any] | None = None,
          presets: Mapping[str, str | Path] | None = None, flavor: str = "native", out: str | Path = "results",
          workers: int | None = None, scheduler: str | None = None, resume: bool = False,
          fmu_dir: str | Path | None = None) -> SweepResult:
    """A Monte Carlo robustness sweep, as ``tcpa-fmi sweep`` runs it; writes ``out/<id>-sweep/``.

    Parameters
    ----------
    scenario : str, Path or Scenario
        Scenario id, path or loaded scenario.
    vary : sequence of str
        ``"component.param=DIST"`` with DIST ``pct:P`` (uniform within +/- P % of the case's value),
        ``uniform:LO,HI`` or ``normal:MEAN,SD`` in the parameter's unit (``--vary``).
    samples : int
        Number of samples; each runs every selected case.
    seed : int
        Sample ``i`` depends on (seed, i) only, whatever the workers.
    cases : sequence of str
        Cases to run (default: all).
    set, presets, flavor, fmu_dir
        As for :func:`run`.
    out : str or Path
        Results root (default ``results``).
    workers : int, optional
        Worker processes of a dask LocalCluster (default: the cores); 1 runs in this process, without dask.
    scheduler : str, optional
        Address of a running dask cluster (``tcp://host:port``) instead of a LocalCluster.
    resume : bool
        Keep the batches an interrupted run of the same sweep completed.

    Returns
    -------
    SweepResult
        Its folder, the rows of ``samples.csv``, the summary and the figures.

    Raises
    ------
    SweepOptionError
        A bad ``vary``, ``samples`` or ``workers``.
    ScenarioError
        As for :func:`run`.
    """
    from tcpa_fmi.orchestration.scenario_settings import scenario_with
    from tcpa_fmi.orchestration.sweeps import SweepOptionError, SweepSpec, on_dask, parse_varies, run_serial, run_sweep

    if scheduler and workers is not None:
        raise SweepOptionError("--workers", workers, "sizes the LocalCluster; with --scheduler the cluster's "
                               "own workers run the sweep")
    if workers is not None and workers < 1:
        raise SweepOptionError("--workers", workers, "must be at least 1")
    loaded = scenario_with(_scenario(scenario), {k: str(v) for k, v in (presets or {}).items()}, dict(set or {}))
    folder = _ensure_built(loaded, flavor, None if fmu_dir is None else Path(fmu_dir))
    spec = SweepSpec(loaded, parse_varies(list(vary)), samples, seed, tuple(cases))
    executor = run_serial if workers == 1 and scheduler is None else on_dask(scheduler, workers)
    return run_sweep(spec, folder, Path(out), executor, resume)


def design(plant: str | Path, controller: str, **options: Any) -> DesignResult:
    """Design, optionally tune, and verify a controller, as ``tcpa-fmi design`` does.

    Arguments and options are those of :func:`tcpa_fmi.orchestration.controller_design.api.design`: ``plant`` a preset
    name or identified ``.toml``, ``controller`` one of ``pi``, ``pi-aw``, ``dob``, ``imc``,
    ``pid2dof``; ``targets``, ``amplitudes`` (step heights [%]), ``tune``, ``fmu_dir``, ...

    Returns
    -------
    DesignResult
        The design (``.gains``), its verification on the FMUs, and the tuning if asked for.
        :func:`tcpa_fmi.orchestration.controller_design.api.write_design` writes the preset and report.
    """
    from tcpa_fmi.orchestration.controller_design import api

    return api.design(plant, controller, **options)


def identify(data: str | Path, order: int, *, out: str | Path | None = None, plot: str | Path | None = None,
             columns: Mapping[str, str] | None = None, decimate: int | None = None) -> IdentifyResult:
    """Identify a Hammerstein plant G(s) from a pulse-response CSV, as ``tcpa-fmi identify`` does.

    Parameters
    ----------
    data : str or Path
        CSV with columns ``time`` [s], ``v`` [V], ``y`` [%] (or others named by ``columns``).
    order : {1, 2, 3}
        Order of G(s).
    out : str or Path, optional
        Preset to write (default: ``data`` with suffix ``.preset.toml``).
    plot : str or Path, optional
        Comparison figure (default: ``data`` with suffix ``.fit.png``).
    columns : mapping, optional
        ``{"v": "reference.r", "y": "plant.y"}``: read v or y (or time) from other columns.
    decimate : int, optional
        Decimation of the record before the N4SID step (default 10: 10 ms for 1 ms data).

    Returns
    -------
    IdentifyResult
        The identification (``.identification.params``, ``.fit_pct`` [%]) and the written files.

    Raises
    ------
    IdentificationDataError
        The data cannot be read (the message names the row or column).
    IdentificationError
        No model could be identified.
    """
    from tcpa_fmi.orchestration.identification_run import identify_file
    from tcpa_fmi.identification.data import IdentificationDataError
    from tcpa_fmi.identification.n4sid import DEFAULT_DECIMATION

    if order not in (1, 2, 3):
        raise IdentificationDataError(f"order = {order!r}: must be 1, 2 or 3")
    data = Path(data)
    return identify_file(data, order, Path(out) if out else data.with_suffix(".preset.toml"),
                         Path(plot) if plot else data.with_suffix(".fit.png"), dict(columns) if columns else None,
                         decimate or DEFAULT_DECIMATION)


def fmu_path(name: str, fmi: int = 2, flavor: str = "native", fmu_dir: str | Path | None = None) -> Path:
    """Path of the built FMU ``name``, building it first if it is missing.

    Parameters
    ----------
    name : str
        FMU name (``PiController``, ``TcpaPlant``, ...; see ``tcpa-fmi list``).
    fmi : {2, 3}
        FMI version (the pythonfmu flavor is FMI 2.0 only).
    flavor : {"native", "python"}
    fmu_dir : str or Path, optional
        Build folder (default :func:`tcpa_fmi.locations.default_fmu_dir`).

    Returns
    -------
    Path
        ``<build folder>/<name>.fmu``, ``fmi3/<name>.fmu`` or ``python/<name>.fmu``.

    Raises
    ------
    MissingFmuError
        No FMU source is named ``name``.
    BuildOptionError
        ``fmi=3`` with the pythonfmu flavor, or a version other than 2 and 3.
    """
    from tcpa_fmi.orchestration.cli.build import BuildOptionError, fmi3_dir, targets
    from tcpa_fmi.locations import default_fmu_dir

    if fmi not in (2, 3):
        raise BuildOptionError(f"fmi = {fmi!r}: must be 2 or 3")
    targets((flavor,), (fmi,))
    dest = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    path = (fmi3_dir(dest) if fmi == 3 else _flavor_dir(dest, flavor)) / f"{name}.fmu"
    if not path.is_file():
        build([name], flavor=flavor, fmi=(fmi,), dest=dest)
    return path


def build(names: Sequence[str] | None = None, *, flavor: str = "all", fmi: Sequence[int] = (2, 3),
          dest: str | Path | None = None, preset: str | Path | None = None) -> list[Path]:
    """Build FMUs, as ``tcpa-fmi build`` does (quietly).

    Parameters
    ----------
    names : sequence of str, optional
        FMUs to build (default: all).
    flavor : {"all", "native", "python"}
    fmi : sequence of int
        FMI versions (2 and/or 3; the pythonfmu flavor is built as 2.0 only).
    dest : str or Path, optional
        Build folder (default :func:`tcpa_fmi.locations.default_fmu_dir`).
    preset : str or Path, optional
        Preset whose tables override the thesis start values.

    Returns
    -------
    list of Path
        The built FMUs.

    Raises
    ------
    MissingFmuError
        An unknown name, or the FMU sources are missing.
    BuildOptionError
        No (flavor, version) pair to build.
    """
    from rich.console import Console

    from tcpa_fmi.orchestration.cli.build import build_all, targets
    from tcpa_fmi.locations import default_fmu_dir

    flavors = FLAVORS if flavor == "all" else (flavor,)
    pairs = targets(tuple(flavors), tuple(fmi))
    return build_all(Path(dest) if dest is not None else default_fmu_dir(), list(names) if names else None,
                     None if preset is None else str(preset), Console(quiet=True),
                     flavors=tuple(dict.fromkeys(f for f, _ in pairs)), fmi_versions=tuple(fmi))
