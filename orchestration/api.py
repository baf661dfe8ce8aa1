"""The commands of tcpa-fmi as Python functions: run, sweep, design, identify, build, validate, references,
reproduce, export-fmu, export-ssp and list, and finding an FMU.

Each function *is* its ``tcpa-fmi`` command: it checks its arguments and does the work; the command
line (:mod:`tcpa_fmi.orchestration.cli`) only parses the options, calls it and prints what it returns.
So both sides give the same files, numbers, warnings and errors.  A warning for the user (a controller
designed for another plant than the run's, :data:`MISMATCH_LOGGER`) is logged; the CLI prints it.
Errors derive from :class:`tcpa_fmi.errors.TcpaFmiError`, with the same messages (:class:`~tcpa_fmi.orchestration.errors.ScenarioError` and its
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
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

if TYPE_CHECKING:
    import numpy as np

    from tcpa_fmi.orchestration.claims import ClaimResult
    from tcpa_fmi.orchestration.controller_design.api import DesignResult
    from tcpa_fmi.orchestration.export_fmu import ExportedFmu
    from tcpa_fmi.orchestration.identification_run import IdentifyResult
    from tcpa_fmi.orchestration.runner import ScenarioRun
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
        The scenario as run (``presets=`` in its components, ``set=`` its ``overrides``).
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


MISMATCH_LOGGER = "tcpa_fmi.mismatch"
"""Logger of the design-mismatch warnings (a controller designed for another plant than the run's); the CLI
prints its records as ``warning: ...``."""


def _scenario(scenario: str | Path | Scenario) -> Scenario:
    from tcpa_fmi.orchestration.scenario import Scenario, load_scenario

    return scenario if isinstance(scenario, Scenario) else load_scenario(str(scenario))


def _flavor_dir(fmu_dir: Path | None, flavor: str) -> Path:
    from tcpa_fmi.fmu.build import flavor_dir
    from tcpa_fmi.locations import default_fmu_dir
    from tcpa_fmi.orchestration.builds import BuildOptionError

    if flavor not in FLAVORS:
        raise BuildOptionError(f"flavor = {flavor!r}: must be one of {', '.join(FLAVORS)}")
    return flavor_dir(Path(fmu_dir) if fmu_dir is not None else default_fmu_dir(), flavor)


def _fmi_dir(fmu_dir: Path | None, flavor: str, fmi: int) -> Path:
    """The folder of this project's FMUs of ``flavor`` and FMI version ``fmi`` (3: the native FMI 3.0 FMUs in
    the build folder's ``fmi3/``)."""
    from tcpa_fmi.locations import default_fmu_dir, fmi3_dir
    from tcpa_fmi.orchestration.builds import BuildOptionError

    if fmi not in (2, 3):
        raise BuildOptionError(f"fmi = {fmi!r}: must be 2 or 3")
    if fmi == 2:
        return _flavor_dir(fmu_dir, flavor)
    if flavor != "native":
        raise BuildOptionError(f"--fmi 3 with --flavor {flavor}: the FMI 3.0 FMUs are native only")
    return fmi3_dir(Path(fmu_dir) if fmu_dir is not None else default_fmu_dir())


def _ensure_built(scenario: Scenario, flavor: str, fmu_dir: Path | None, fmi: int = 2) -> Path:
    """The FMU folder of ``flavor`` and ``fmi``; from the default build folder, the scenario's missing FMUs are
    built first (an FMU file the scenario names is its own)."""
    folder = _fmi_dir(fmu_dir, flavor, fmi)
    if fmu_dir is None:
        for name in sorted({c.fmu for c in scenario.components.values() if c.file is None}):
            fmu_path(name, fmi, flavor)
    return folder


def _options(set: Mapping[str, Any] | None, presets: Mapping[str, str | Path] | None) -> tuple[dict, dict]:
    """``set=`` and ``presets=`` as the master takes them: ``{"c.v": value}``, ``{component: preset}``."""
    return dict(set or {}), {k: str(v) for k, v in (presets or {}).items()}


def warn_mismatch(scenario: Scenario, presets: Mapping[str, str], overrides: Mapping[str, Any]) -> list[str]:
    """Log (on :data:`MISMATCH_LOGGER`) and return one warning per controller designed for another plant.

    See :func:`tcpa_fmi.orchestration.controller_design.mismatch.mismatch_warnings`.
    """
    from tcpa_fmi.orchestration.controller_design.mismatch import mismatch_warnings

    texts = mismatch_warnings(scenario, dict(presets), dict(overrides))
    for text in texts:
        logging.getLogger(MISMATCH_LOGGER).warning("%s", text)
    return texts


def run_and_identify(scenario: Scenario, fmu_dir: Path, out: Path | None, overrides=None, presets=None,
                     loop: str = "native", on_case: Callable[[Any], None] | None = None,
                     cases: Sequence[str] | None = None, keep_results: bool = False) -> ScenarioRun:
    """:func:`~tcpa_fmi.orchestration.runner.run_scenario`, then the scenario's ``[identify]`` if it has one.

    The identification reads the written CSVs, so it runs only with ``out``; its wall time is added to
    the run's ``timings`` as ``identify``.  Top-level, so the worker processes of ``reproduce`` can run it.
    """
    from dataclasses import replace

    from tcpa_fmi.orchestration.identification_run import identify_scenario_run
    from tcpa_fmi.orchestration.runner import run_scenario, timed

    done = run_scenario(scenario, fmu_dir, out, overrides, presets, on_case=on_case, loop=loop, cases=cases,
                        keep_results=keep_results)
    if scenario.identify is None or out is None:
        return done
    timings = dict(done.timings)
    with timed(timings, "identify"):
        identified = identify_scenario_run(done)
    return replace(identified, timings=timings, results=done.results)


def run(scenario: str | Path | Scenario, *, cases: Sequence[str] | None = None,
        set: Mapping[str, Any] | None = None, presets: Mapping[str, str | Path] | None = None,
        flavor: str = "native", out: str | Path | None = None, fmu_dir: str | Path | None = None,
        loop: str = "native", on_case: Callable[[Any], None] | None = None, fmi: int = 2) -> RunResult:
    """Co-simulate a scenario's cases with FMPy: ``tcpa-fmi run``.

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
        as the CLI does.  Default: nothing is written (a frequency response analysis needs it).
    fmu_dir : str or Path, optional
        Build folder (native FMUs in it, pythonfmu ones in its ``python/``); default
        :func:`tcpa_fmi.locations.default_fmu_dir`, whose missing FMUs are built first.
    loop : {"native", "python"}
        The master's loop: compiled C or the Python reference (bit-identical results).
    on_case : callable, optional
        Called after each case (an FRA: after each frequency point), for progress reporting.
    fmi : {2, 3}
        FMI version of this project's FMUs (``--fmi``): 3 runs the native FMI 3.0 FMUs of the build folder's
        ``fmi3/`` (the same results as FMI 2.0 within 1e-12 of each signal's range).  An FMU file the scenario
        names runs in its own version either way.

    Returns
    -------
    RunResult

    Raises
    ------
    ScenarioError
        Unknown scenario, case, component or variable; ``OverrideError`` (a ScenarioError) for a
        ``set`` value the variable's type cannot take; an FRA without ``out`` or with ``set``/``presets``.
    MissingFmuError
        An FMU is missing from an explicit ``fmu_dir``.
    SimulationError
        An FMU call failed.
    """
    from tcpa_fmi.orchestration.errors import ScenarioError
    from tcpa_fmi.orchestration.report import write_report
    from tcpa_fmi.orchestration.start_values import with_options

    loaded = _scenario(scenario)
    overrides, chosen = _options(set, presets)
    if loaded.fra is not None:
        from tcpa_fmi.orchestration.fra import run_fra_scenario

        if out is None:
            raise ScenarioError(loaded.path, "fra", loaded.id, "a frequency response analysis writes its results: "
                                                               "give out= (tcpa-fmi run writes them to --out)")
        if overrides or chosen:
            raise ScenarioError(loaded.path, "fra", loaded.id, "--set and --preset do not apply to an FRA")
        folder = _ensure_built(loaded, flavor, None if fmu_dir is None else Path(fmu_dir), fmi)
        done = run_fra_scenario(loaded, folder, Path(out), on_point=on_case, loop=loop)
    else:
        warn_mismatch(loaded, chosen, overrides)
        loaded = with_options(loaded, chosen, overrides)
        folder = _ensure_built(loaded, flavor, None if fmu_dir is None else Path(fmu_dir), fmi)
        done = run_and_identify(loaded, folder, None if out is None else Path(out), None, None, loop,
                                on_case, cases, keep_results=True)
    files: list[Path] = []
    if out is not None:
        report = write_report([done], Path(out))
        files = sorted(done.out_dir.glob("*.csv")) + [done.out_dir / "metrics.json", *done.figures, report]
    metrics = {e["case"]: e["metrics"] for e in done.entries}
    return RunResult(loaded, done.results, metrics, done.claims, done.out_dir, files)


def sweep(scenario: str | Path | Scenario, vary: Sequence[str], samples: int, *, seed: int = 0,
          cases: Sequence[str] = (), set: Mapping[str, Any] | None = None,
          presets: Mapping[str, str | Path] | None = None, flavor: str = "native", out: str | Path = "results",
          workers: int | None = None, scheduler: str | None = None, resume: bool = False,
          fmu_dir: str | Path | None = None, progress: Callable[[int, int], None] | None = None,
          worker_log_level: int | None = None, csv: bool | None = None, fmi: int = 2) -> SweepResult:
    """A Monte Carlo robustness sweep: ``tcpa-fmi sweep``; writes ``out/<id>-sweep/``.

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
    set, presets, flavor, fmu_dir, fmi
        As for :func:`run` (the design-mismatch warning too).
    out : str or Path
        Results root (default ``results``).
    workers : int, optional
        Worker processes of a dask LocalCluster (default: the cores); 1 runs in this process, without dask.
    scheduler : str, optional
        Address of a running dask cluster (``tcp://host:port``) instead of a LocalCluster.
    resume : bool
        Keep the batches an interrupted run of the same sweep completed.
    progress : callable, optional
        Called with (samples done, samples) once the sweep is planned and after each batch.
    worker_log_level : int, optional
        Level of the dask workers' loggers (``logging.CRITICAL`` keeps their FMU messages quiet).
    csv : bool, optional
        Write ``samples.csv`` beside ``samples.parquet`` (default: up to 10,000 runs).

    Returns
    -------
    SweepResult
        Its folder, the summary and the figures; its rows (``samples.parquet``) on demand.

    Raises
    ------
    SweepOptionError
        A bad ``vary``, ``samples`` or ``workers``.
    ScenarioError
        As for :func:`run`.
    """
    from tcpa_fmi.orchestration.start_values import with_options
    from tcpa_fmi.orchestration.sweeps import SweepOptionError, SweepSpec, on_dask, parse_varies, run_serial, run_sweep

    if scheduler and workers is not None:
        raise SweepOptionError("--workers", workers, "sizes the LocalCluster; with --scheduler the cluster's "
                               "own workers run the sweep")
    if workers is not None and workers < 1:
        raise SweepOptionError("--workers", workers, "must be at least 1")
    loaded = _scenario(scenario)
    overrides, chosen = _options(set, presets)
    warn_mismatch(loaded, chosen, overrides)
    loaded = with_options(loaded, chosen, overrides)
    varies = parse_varies(list(vary))
    for drawn in varies:
        if drawn.target in loaded.overrides:  # --set is above the case, a drawn value is the case's
            raise SweepOptionError("--vary", drawn.text, f"--set {drawn.target} fixes the value the sweep draws")
    folder = _ensure_built(loaded, flavor, None if fmu_dir is None else Path(fmu_dir), fmi)
    spec = SweepSpec(loaded, varies, samples, seed, tuple(cases))
    executor = run_serial if workers == 1 and scheduler is None else on_dask(scheduler, workers, worker_log_level)
    return run_sweep(spec, folder, Path(out), executor, resume, progress=progress, csv=csv)


def design(plant: str | Path, controller: str, *, out: str | Path | None = None, report: str | Path | None = None,
           command: str | None = None, **options: Any) -> DesignResult:
    """Design, optionally tune, and verify a controller: ``tcpa-fmi design``.

    Arguments and options are those of :func:`tcpa_fmi.orchestration.controller_design.api.design`: ``plant`` a preset
    name or identified ``.toml``, ``controller`` one of ``pi``, ``pi-aw``, ``dob``, ``imc``,
    ``pid2dof``; ``targets``, ``amplitudes`` (step heights [%]), ``tune``, ``robust`` (needs ``tune``),
    ``samples`` (>= 2), ``fmu_dir``, ...

    Parameters
    ----------
    out : str or Path, optional
        Controller preset to write (``.toml``), once the design is verified.
    report : str or Path, optional
        Folder for ``design.json``, ``design.md`` and the figures.
    command : str, optional
        The command line recorded in the preset's ``[design]`` table (default: this call, as text).

    Returns
    -------
    DesignResult
        The design (``.gains``), its verification on the FMUs, the tuning if asked for, and ``files``,
        what was written.

    Raises
    ------
    ScenarioError
        ``out`` not a ``.toml``; ``robust`` or ``max_evaluations`` without ``tune``; ``samples`` < 2.
    InfeasibleTargetError
        A target is not met (without ``best_effort``); nothing is written.
    """
    from dataclasses import replace

    from tcpa_fmi.orchestration.controller_design import api
    from tcpa_fmi.orchestration.errors import ScenarioError

    if out is not None and Path(out).suffix != ".toml":
        raise ScenarioError("-o", "-o", str(out), "must be a .toml file")
    result = api.design(plant, controller, **options)
    if out is None and report is None:
        return result
    text = command or f"tcpa_fmi.design({str(plant)!r}, {controller!r})"
    written = api.write_design(result, None if out is None else Path(out), None if report is None else Path(report),
                               text, options.get("fmu_dir"))
    return replace(result, files=written)


IDENTIFY_COLUMNS = ("time", "v", "y")
"""The signals ``identify`` reads, which ``columns=`` may map to other CSV columns."""


def identify(data: str | Path, order: int, *, out: str | Path | None = None, plot: str | Path | None = None,
             columns: Mapping[str, str] | None = None, decimate: int | None = None) -> IdentifyResult:
    """Identify a Hammerstein plant G(s) from a pulse-response CSV: ``tcpa-fmi identify``.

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
        Decimation of the record before the N4SID step (default 10: 10 ms for 1 ms data), >= 1.

    Returns
    -------
    IdentifyResult
        The identification (``.identification.params``, ``.fit_pct`` [%]) and the written files.

    Raises
    ------
    IdentificationDataError
        A bad ``order``, ``columns`` or ``decimate``, or data that cannot be read (the message names the
        row or column).
    IdentificationError
        No model could be identified.
    """
    from tcpa_fmi.identification.data import IdentificationDataError
    from tcpa_fmi.identification.n4sid import DEFAULT_DECIMATION
    from tcpa_fmi.orchestration.identification_run import identify_file

    if order not in (1, 2, 3):
        raise IdentificationDataError(f"order = {order!r}: must be 1, 2 or 3")
    for name in columns or {}:
        if name not in IDENTIFY_COLUMNS:
            raise IdentificationDataError(f"--column {name}={columns[name]}: must be time=..., v=... or y=...")
    if decimate is not None and decimate < 1:
        raise IdentificationDataError(f"--decimate {decimate}: must be >= 1")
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
    from tcpa_fmi.locations import default_fmu_dir, fmi3_dir
    from tcpa_fmi.orchestration.builds import targets

    targets((flavor,), (fmi,))
    dest = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    path = (fmi3_dir(dest) if fmi == 3 else _flavor_dir(dest, flavor)) / f"{name}.fmu"
    if not path.is_file():
        build([name], flavor=flavor, fmi=(fmi,), dest=dest)
    return path


def build(names: Sequence[str] | None = None, *, flavor: str = "all", fmi: Sequence[int] = (2, 3),
          dest: str | Path | None = None, preset: str | Path | None = None,
          on_built: Callable[[Path], None] | None = None) -> list[Path]:
    """Build FMUs: ``tcpa-fmi build``.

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
    on_built : callable, optional
        Called with each FMU's path as it is built.

    Returns
    -------
    list of Path
        The built FMUs.

    Raises
    ------
    MissingFmuError
        An unknown name, or the FMU sources are missing.
    BuildOptionError
        An unknown flavor or version, or no (flavor, version) pair to build.
    """
    from tcpa_fmi.locations import default_fmu_dir
    from tcpa_fmi.orchestration.builds import build_all, targets

    flavors = FLAVORS if flavor == "all" else (flavor,)
    pairs = targets(tuple(flavors), tuple(fmi))
    return build_all(Path(dest) if dest is not None else default_fmu_dir(), list(names) if names else None,
                     None if preset is None else str(preset), flavors=tuple(dict.fromkeys(f for f, _ in pairs)),
                     fmi_versions=tuple(fmi), on_built=on_built)


FRA_NOT_REPLAYED = "a frequency response sweep (about 20 million steps): its properties are tested, its result not replayed"
"""Why ``validate`` and ``references`` leave an FRA scenario out."""


@dataclass(frozen=True)
class Validation:
    """What :func:`validate` found.

    Attributes
    ----------
    problems : list of str
        One line per difference from a reference, ``[flavor] ...``; empty if everything agrees.
    fmus, scenarios : list of str
        The FMUs checked and the scenarios replayed.
    not_replayed : list of str
        Scenarios asked for but not replayed (FRA, :data:`FRA_NOT_REPLAYED`).
    flavors : list of str
        The flavors checked.
    """

    problems: list[str]
    fmus: list[str]
    scenarios: list[str]
    not_replayed: list[str]
    flavors: list[str]


def _scenario_ids(scenarios: Sequence[str] | None, no_scenarios: bool) -> tuple[list[str], list[str]]:
    """(replayed, not replayed) of the scenarios asked for (default: all; none with ``no_scenarios``)."""
    from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario

    requested = [] if no_scenarios else list(scenarios or available_scenarios())
    replayed = [n for n in requested if load_scenario(n).fra is None]
    return replayed, sorted(set(requested) - set(replayed))


def validate(fmu_dir: str | Path | None = None, *, flavor: str = "all", scenarios: Sequence[str] | None = None,
             no_scenarios: bool = False, fmus: Sequence[str] | None = None,
             on_status: Callable[[str], None] | None = None) -> Validation:
    """Check every FMU and replay the scenarios against the committed references: ``tcpa-fmi validate``.

    Parameters
    ----------
    fmu_dir : str or Path, optional
        Build folder (default :func:`tcpa_fmi.locations.default_fmu_dir`); nothing is built.
    flavor : {"all", "native", "python"}
    scenarios : sequence of str, optional
        Scenario ids to replay (default: all but the FRA).
    no_scenarios : bool
        Check the FMUs only.
    fmus : sequence of str, optional
        FMU names to check (default: all).
    on_status : callable, optional
        Called with what is being checked (``"FMU Reference (native)"``), for progress reporting.

    Raises
    ------
    MissingFmuError
        ``fmus`` names no FMU source.
    """
    from tcpa_fmi.locations import fmu_sources_dir
    from tcpa_fmi.orchestration.errors import MissingFmuError
    from tcpa_fmi.orchestration.scenario import load_scenario
    from tcpa_fmi.orchestration.validation import check_fmu, check_scenario, fmu_names

    flavors = list(FLAVORS) if flavor == "all" else [flavor]
    folders = {f: _flavor_dir(None if fmu_dir is None else Path(fmu_dir), f) for f in flavors}
    sources = fmu_sources_dir()
    names = fmu_names(sources)
    unknown = sorted(set(fmus or []) - set(names))
    if unknown:
        raise MissingFmuError(f"--fmu: no FMU source named {', '.join(unknown)} (known: {', '.join(names)})")
    names = [n for n in names if not fmus or n in fmus]
    replayed, skipped = _scenario_ids(scenarios, no_scenarios)
    status = on_status or (lambda text: None)
    problems = []
    for f in flavors:
        for name in names:
            status(f"FMU {name} ({f})")
            problems += [f"[{f}] {p}" for p in check_fmu(name, folders[f] / f"{name}.fmu", sources / name)]
        for scenario_id in replayed:
            status(f"scenario {scenario_id} ({f})")
            problems += [f"[{f}] {p}" for p in check_scenario(load_scenario(scenario_id), folders[f])]
    return Validation(problems, names, replayed, skipped, flavors)


def references(fmu_dir: str | Path | None = None, *, flavor: str = "native", scenarios: Sequence[str] | None = None,
               no_scenarios: bool = False) -> dict[str, list[Path]]:
    """Rewrite the committed reference results (after a deliberate change): ``tcpa-fmi references``.

    Returns
    -------
    dict of str to list of Path
        FMU or scenario name -> the reference files written for it (FMUs first).
    """
    from tcpa_fmi.locations import fmu_sources_dir
    from tcpa_fmi.orchestration.scenario import load_scenario
    from tcpa_fmi.orchestration.validation import fmu_names, write_fmu_reference, write_scenario_reference

    folder = _flavor_dir(None if fmu_dir is None else Path(fmu_dir), flavor)
    sources = fmu_sources_dir()
    written = {name: write_fmu_reference(name, folder / f"{name}.fmu", sources / name) for name in fmu_names(sources)}
    for scenario_id in _scenario_ids(scenarios, no_scenarios)[0]:
        written[scenario_id] = write_scenario_reference(load_scenario(scenario_id), folder)
    return written


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` did: the runs, the report and where the wall time [s] went."""

    runs: list[ScenarioRun]
    report: Path
    build_seconds: float | None
    report_seconds: float
    total_seconds: float


def _steps(scenario: Scenario) -> float:
    return len(scenario.cases()) * scenario.stop_time / scenario.step_size


def progress_total(scenarios: Sequence[Scenario]) -> int:
    """Units of progress of running ``scenarios``: their cases, an FRA's (condition, frequency) points."""
    return sum(len(s.fra.conditions) * len(s.fra.frequencies) if s.fra else len(s.cases()) for s in scenarios)


def run_scenarios(scenarios: Sequence[Scenario], fmu_dir: Path, out: Path, loop: str = "native", jobs: int = 1,
                  on_progress: Callable[[int], None] | None = None,
                  before_wait: Callable[[], None] | None = None) -> list[ScenarioRun]:
    """Run ``scenarios`` and write their results; return the runs in the order given.

    With ``jobs`` > 1 in one pool of that many workers (:func:`~tcpa_fmi.orchestration.scenario_pool.run_pooled`),
    else one after the other here: an FRA first, over all cores by itself, then the others longest first.
    ``on_progress(n)`` is called as cases (FRA points) complete.
    """
    from tcpa_fmi.orchestration.fra import run_fra_scenario

    advance = on_progress or (lambda n: None)
    if jobs > 1:
        from tcpa_fmi.orchestration.scenario_pool import run_pooled

        return run_pooled(list(scenarios), fmu_dir, out, loop, jobs, run_and_identify, on_progress=on_progress,
                          before_wait=before_wait)
    if before_wait is not None:
        before_wait()
    runs: dict[str, ScenarioRun] = {}
    for scenario in scenarios:
        if scenario.fra is not None:
            runs[scenario.id] = run_fra_scenario(scenario, fmu_dir, out, on_point=lambda p: advance(1), loop=loop)
    for scenario in sorted((s for s in scenarios if s.fra is None), key=_steps, reverse=True):
        runs[scenario.id] = run_and_identify(scenario, fmu_dir, out, loop=loop, on_case=lambda case: advance(1))
    return [runs[s.id] for s in scenarios]


def reproduce(out: str | Path = "results", *, fmu_dir: str | Path | None = None, flavor: str = "native",
              fmi: int = 2,
              loop: str = "native", only: Sequence[str] | None = None, jobs: int | None = None, build: bool = True,
              on_built: Callable[[Path], None] | None = None, on_progress: Callable[[int], None] | None = None,
              before_wait: Callable[[], None] | None = None) -> Reproduction:
    """Build the FMUs, run every thesis scenario and write the report: ``tcpa-fmi reproduce``.

    Parameters
    ----------
    out : str or Path
        Results root.
    fmu_dir : str or Path, optional
        Build folder (default :func:`tcpa_fmi.locations.default_fmu_dir`).
    flavor : {"native", "python"}
    loop : {"native", "python"}
    only : sequence of str, optional
        Scenario ids (default: all).
    jobs : int, optional
        Worker processes (default: the cores).
    fmi : {2, 3}
        FMI version of the FMUs (``--fmi``, as for :func:`run`).
    build : bool
        Build every FMU first (both flavors, FMI 2.0; with ``fmi=3`` the native FMI 3.0 ones).
    on_built, on_progress, before_wait : callable, optional
        Progress reporting: each built FMU; ``n`` more cases done; the runs about to start.
    """
    import os
    import time

    from tcpa_fmi.locations import default_fmu_dir
    from tcpa_fmi.orchestration import builds
    from tcpa_fmi.orchestration.report import write_report
    from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario

    start = time.perf_counter()
    dest = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    scenarios = [load_scenario(name) for name in (only or available_scenarios())]
    folder = _fmi_dir(dest, flavor, fmi)
    build_seconds = None
    if build:
        builds.build_all(dest, on_built=on_built, fmi_versions=(fmi,) if fmi == 3 else (2,),
                         flavors=("native",) if fmi == 3 else builds.FLAVORS)
        build_seconds = time.perf_counter() - start
    if loop == "native":
        from tcpa_fmi.orchestration.native_loop import build_library

        build_library()  # once here, not in each worker
    runs = run_scenarios(scenarios, folder, Path(out), loop, jobs or os.cpu_count() or 1, on_progress, before_wait)
    report_start = time.perf_counter()
    report = write_report(runs, Path(out))
    report_seconds = time.perf_counter() - report_start
    return Reproduction(runs, report, build_seconds, report_seconds, time.perf_counter() - start)


def export_fmu(scenario: str | Path | Scenario, output: str | Path, *, case: str | None = None, fmi: int = 2,
               inputs: Sequence[str] = (), platforms: Sequence[str] = (), set: Mapping[str, Any] | None = None,
               presets: Mapping[str, str | Path] | None = None,
               fmu_dir: str | Path | None = None) -> ExportedFmu:
    """One case of a scenario as one co-simulation FMU (the closed loop): ``tcpa-fmi export-fmu``.

    Parameters
    ----------
    scenario : str, Path or Scenario
    output : str or Path
        The ``.fmu`` to write (atomically).
    case : str, optional
        Case name (default: the scenario's first).
    fmi : {2, 3}
        FMI version of the loop FMU and its component FMUs.
    inputs : sequence of str
        ``component.variable`` inputs to make inputs of the loop FMU.
    platforms : sequence of str
        FMI platform folders of the binaries, or ``host`` (default: every one of the version).
    set, presets
        As for :func:`run` (the design-mismatch warning too).
    fmu_dir : str or Path, optional
        Build folder: FMI 2.0 FMUs in it, FMI 3.0 in its ``fmi3/`` (default
        :func:`tcpa_fmi.locations.default_fmu_dir`); nothing is built.
    """
    from tcpa_fmi.locations import default_fmu_dir
    from tcpa_fmi.orchestration.export_fmu import export_fmu as export
    from tcpa_fmi.orchestration.export_fmu.export import select_platforms
    from tcpa_fmi.orchestration.start_values import with_options

    loaded = _scenario(scenario)
    overrides, chosen = _options(set, presets)
    warn_mismatch(loaded, chosen, overrides)
    loaded = with_options(loaded, chosen, overrides)
    folder = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    return export(loaded, case, folder, Path(output), fmi_version=fmi, inputs=list(inputs),
                  platforms=select_platforms(loaded, list(platforms), fmi))


def run_ssp(package: str | Path, *, parameter_set: str | None = None, stop_time: float | None = None,
            step_size: float | None = None, out: str | Path | None = None, loop: str = "native") -> RunResult:
    """Co-simulate an SSP 1.0 package: ``tcpa-fmi run SYSTEM.ssp`` (:mod:`tcpa_fmi.orchestration.ssp_in`).

    Parameters
    ----------
    package : str or Path
        The ``.ssp`` file (its FMUs inside it, unpacked into a private temporary folder).
    parameter_set : str, optional
        On each element with a parameter set of this name, apply only its bindings of that set
        (``--parameter-set``; default: every binding).
    stop_time : float, optional
        [s], default: the package's ``DefaultExperiment``.
    step_size : float, optional
        Communication step [s], default: the one ``export-ssp`` wrote (SSP 1.0 has none).
    out : str or Path, optional
        Results root: writes ``out/<system name>/<case>.csv`` (and ``metrics.json`` for a package
        ``export-ssp`` wrote).  Default: nothing is written.
    loop : {"native", "python"}
        The master's loop.

    Returns
    -------
    RunResult
        One case; its metrics only for a package ``export-ssp`` wrote; no claims.

    Raises
    ------
    SspError
        A malformed package (naming the archive entry and the element), no stop time or step size.
    FmuFileError
        An archive entry that would land outside the unpacking folder.
    """
    from tcpa_fmi.orchestration.ssp_in import run_ssp as run_package

    scenario, case, result, metrics, files = run_package(package, out, parameter_set=parameter_set,
                                                         stop_time=stop_time, step_size=step_size, loop=loop)
    out_dir = files[0].parent if files else None
    return RunResult(scenario, {case.name: result}, {case.name: metrics} if metrics else {}, [], out_dir, files)


@dataclass(frozen=True)
class ExportedSsp:
    """What :func:`export_ssp` wrote: ``path``, the package of ``case`` of ``scenario``."""

    scenario: Scenario
    case: Any
    path: Path


def export_ssp(scenario: str | Path | Scenario, output: str | Path, *, case: str | None = None,
               set: Mapping[str, Any] | None = None, presets: Mapping[str, str | Path] | None = None,
               flavor: str = "native", fmu_dir: str | Path | None = None) -> ExportedSsp:
    """One case of a scenario as an SSP 1.0 package: ``tcpa-fmi export-ssp``.

    ``set``, ``presets`` (the design-mismatch warning too) and ``fmu_dir`` as for :func:`run`, but nothing is
    built; the package's parameter bindings are the start values ``run`` sets.
    """
    from tcpa_fmi.orchestration.ssp import export_ssp as export, find_case
    from tcpa_fmi.orchestration.start_values import with_options

    loaded = _scenario(scenario)
    overrides, presets_chosen = _options(set, presets)
    warn_mismatch(loaded, presets_chosen, overrides)
    loaded = with_options(loaded, presets_chosen, overrides)
    chosen = find_case(loaded, case)
    return ExportedSsp(loaded, chosen, export(loaded, chosen, _flavor_dir(fmu_dir, flavor), Path(output)))


@dataclass(frozen=True)
class Listing:
    """What :func:`listing` found.

    Attributes
    ----------
    scenarios : list of Scenario
        The shipped scenarios.
    fmus : dict of str to dict of str to bool
        FMU name -> {"native FMI 2.0", "native FMI 3.0", "pythonfmu"} -> built in ``build``.
    sources, build : Path
        The FMU sources and the build folder.
    loop_caches : list of Path
        Folders the compiled C loops are cached in, first choice first.
    """

    scenarios: list[Scenario]
    fmus: dict[str, dict[str, bool]]
    sources: Path
    build: Path
    loop_caches: list[Path]


def listing(fmu_dir: str | Path | None = None) -> Listing:
    """The scenarios and FMUs, and where the FMUs are built: ``tcpa-fmi list``."""
    from tcpa_fmi.fmu.build import fmu_sources
    from tcpa_fmi.locations import default_fmu_dir, fmi3_dir, fmu_sources_dir
    from tcpa_fmi.orchestration.export_fmu.build import cache_dirs as export_dirs
    from tcpa_fmi.orchestration.native_loop.build import cache_dirs as loop_dirs
    from tcpa_fmi.orchestration.scenario import available_scenarios, load_scenario

    build_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    sources = fmu_sources_dir()
    folders = {"native FMI 2.0": build_dir, "native FMI 3.0": fmi3_dir(build_dir),
               "pythonfmu": _flavor_dir(build_dir, "python")}
    fmus = {s.name: {label: (folder / f"{s.name}.fmu").is_file() for label, folder in folders.items()}
            for s in (fmu_sources(sources) if sources.is_dir() else [])}
    return Listing([load_scenario(n) for n in available_scenarios()], fmus, sources, build_dir,
                   [Path(p) for p in (*loop_dirs(), *export_dirs())])
