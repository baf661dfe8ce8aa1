"""Validate FMUs and scenarios against committed reference results.

Per FMU, a reference case in the FMI Cross-Check layout beside its source
(``fmus/<Name>/<Name>_in.csv``, ``<Name>_ref.csv``, ``<Name>_ref.opt``); per
scenario, its cases' results decimated to every ``SCENARIO_DECIMATION``-th
step in ``orchestration/reference_results/<id>/<case>.csv``.  Both are
written by :func:`write_fmu_reference` / :func:`write_scenario_reference`
(``tcpa-fmi references``) and replayed by :func:`validate_all`
(``tcpa-fmi validate``), which also runs :func:`fmpy.validation.validate_fmu`.

Signals are compared with FMPy's band comparison
(:func:`fmpy.util.validate_signal`, the FMI Cross-Check tool's) with no
horizontal tolerance and a vertical half-width of ``REL_TOL`` times the
reference signal's range, and no outlier allowed.  Every check that cannot be
made (missing or unreadable file, FMU not built, a scenario skipped) is a
problem too, so success means everything was checked.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, validate_signal
from fmpy.validation import validate_fmu

from tcpa_fmi.orchestration.results import atomic_path, write_case_csv

REL_TOL = 1e-6
"""Vertical half-width of the band, relative to the reference signal's range."""

SCENARIO_DECIMATION = 200
"""Scenario references keep every 200th step (0.2 s at 1 ms)."""

REFERENCE_RESULTS = Path(str(resources.files("tcpa_fmi.orchestration").joinpath("reference_results")))


@dataclass(frozen=True)
class Problem:
    """One failed check: what (FMU or scenario/case), which variable, when, by how much."""

    subject: str
    message: str
    variable: str = ""
    time: float | None = None
    deviation: float | None = None
    tolerance: float | None = None

    def __str__(self) -> str:
        where = f"{self.subject}" + (f" {self.variable}" if self.variable else "")
        detail = ""
        if self.time is not None:
            detail = f" at t = {self.time:g} s: deviation {self.deviation:.3g}, tolerance {self.tolerance:.3g}"
        return f"{where}: {self.message}{detail}"


def input_spec() -> dict:
    """The reference-case input signals (``orchestration/reference_inputs.toml``)."""
    text = resources.files("tcpa_fmi.orchestration").joinpath("reference_inputs.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def _input_array(signals: dict[str, list], stop_time: float) -> np.ndarray | None:
    """Piecewise-constant inputs as an FMPy input array (repeated times mark the steps)."""
    if not signals:
        return None
    times = sorted({0.0, stop_time} | {float(t) for points in signals.values() for t, _ in points})
    rows = []
    for t in times:
        before = {name: _held(points, t, left=True) for name, points in signals.items()}
        after = {name: _held(points, t, left=False) for name, points in signals.items()}
        if t > 0.0 and before != after:
            rows.append((t, *before.values()))
        rows.append((t, *after.values()))
    return np.array(rows, dtype=[("time", np.float64)] + [(name, np.float64) for name in signals])


def _held(points: list, t: float, left: bool) -> float:
    value = 0.0
    for start, v in points:
        if start < t or (start == t and not left):
            value = float(v)
    return value


def _opt_text(start: float, stop: float, step: float) -> str:
    return f"StartTime, {start!r}\nStopTime, {stop!r}\nStepSize, {step!r}\nRelTol, {REL_TOL!r}\n"


def read_opt(path: Path) -> dict[str, float]:
    """Read a Cross-Check ``_ref.opt`` file (``Key, value`` lines)."""
    values = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip():
            key, _, value = line.partition(",")
            values[key.strip()] = float(value)
    for key in ("StartTime", "StopTime", "StepSize"):
        if key not in values:
            raise ValueError(f"{path}: no {key}")
    return values


def simulate_reference_case(fmu: Path, inputs: np.ndarray | None, opt: dict[str, float],
                            output_interval: float) -> np.ndarray:
    """Run ``fmu`` with FMPy's simulate_fmu on the reference inputs, recording every output.

    FMPy's co-simulation steps by the output interval, so the FMU is stepped (and recorded) at the
    case's ``StepSize`` and the result decimated to ``output_interval`` afterwards.
    """
    md = read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    step = opt["StepSize"]
    every = round(output_interval / step)
    if every < 1 or abs(every * step - output_interval) > 1e-9 * output_interval:
        raise ValueError(f"{fmu.name}: output interval {output_interval} s is not a multiple of the step {step} s")
    result = simulate_fmu(str(fmu), start_time=opt["StartTime"], stop_time=opt["StopTime"], step_size=step,
                          output_interval=step, input=inputs, output=outputs)
    return result[::every]


def write_fmu_reference(name: str, fmu: Path, folder: Path) -> list[Path]:
    """Generate the Cross-Check reference case of FMU ``name`` into ``folder``."""
    spec = input_spec()
    stop, step, interval = spec["stop_time"], spec["step_size"], spec["output_interval"]
    md = read_model_description(str(fmu))
    signals = {v.name: [[0.0, float(v.start or 0.0)]] for v in md.modelVariables
               if v.causality == "input" and v.type == "Real"}
    signals.update(spec.get(name, {}))
    inputs = _input_array(signals, stop)
    result = simulate_reference_case(fmu, inputs, {"StartTime": 0.0, "StopTime": stop, "StepSize": step}, interval)
    written = []
    if inputs is not None:
        write_case_csv(folder / f"{name}_in.csv", inputs)
        written.append(folder / f"{name}_in.csv")
    write_case_csv(folder / f"{name}_ref.csv", result)
    with atomic_path(folder / f"{name}_ref.opt") as tmp:
        tmp.write_text(_opt_text(0.0, stop, step), encoding="utf-8")
    return written + [folder / f"{name}_ref.csv", folder / f"{name}_ref.opt"]


ROUND_OFF = 1e-12
"""Signals whose reference range is below this are numerically zero and compared absolutely."""


def compare(subject: str, result: np.ndarray, reference: np.ndarray) -> list[Problem]:
    """Band comparison of every reference signal; one problem per signal with outliers."""
    problems = []
    t_ref = np.array(reference["time"], dtype=float)
    if t_ref.size < 2 or np.any(np.diff(t_ref) <= 0):
        return [Problem(subject, "reference time column is not increasing")]
    t = np.array(result["time"], dtype=float)
    if t[-1] < t_ref[-1] - 1e-9:
        return [Problem(subject, f"result stops at t = {t[-1]:g} s before the reference's {t_ref[-1]:g} s")]
    for name in reference.dtype.names[1:]:
        if name not in result.dtype.names:
            problems.append(Problem(subject, "missing from the result", name))
            continue
        y_ref = np.array(reference[name], dtype=float)
        y = np.array(result[name], dtype=float)
        span = float(np.max(y_ref) - np.min(y_ref))
        if span < ROUND_OFF:
            # numerically zero (e.g. the IMC model error on the nominal plant, 1e-17 %): a band relative
            # to a range of round-off would compare round-off; compare within ROUND_OFF absolute instead
            tolerance = ROUND_OFF
            t_cmp, y_cmp = t_ref, np.interp(t_ref, t, y)
            outside = ~(np.abs(y_cmp - y_ref) <= ROUND_OFF)
        else:
            tolerance = span * REL_TOL
            t_cmp, y_cmp = t, y
            _, _, _, outside = validate_signal(t, y, t_ref.copy(), y_ref, num=t_ref.size, dx=1, dy=REL_TOL)
        if np.any(outside) or not np.all(np.isfinite(y)):
            k = int(np.flatnonzero(outside)[0]) if np.any(outside) else int(np.flatnonzero(~np.isfinite(y_cmp))[0])
            deviation = abs(y_cmp[k] - float(np.interp(t_cmp[k], t_ref, y_ref)))
            problems.append(Problem(subject, f"{int(np.sum(outside))} sample(s) outside the band", name,
                                    float(t_cmp[k]), deviation, tolerance))
    return problems


def _read_reference(path: Path, subject: str) -> tuple[np.ndarray | None, list[Problem]]:
    if not path.is_file():
        return None, [Problem(subject, f"reference file {path} is missing")]
    try:
        data = read_csv(str(path))
    except Exception as exc:  # FMPy raises several types for malformed CSVs
        return None, [Problem(subject, f"reference file {path} is unreadable: {exc}")]
    if data.dtype.names is None or data.dtype.names[0] != "time" or data.size < 2:
        return None, [Problem(subject, f"reference file {path} is truncated or has no time column")]
    if np.any(np.diff(data["time"]) < 0):
        k = int(np.flatnonzero(np.diff(data["time"]) < 0)[0]) + 1
        return None, [Problem(subject, f"reference file {path}: time decreases at data row {k + 1}")]
    return data, []


def check_fmu(name: str, fmu: Path, folder: Path) -> list[Problem]:
    """validate_fmu, then the replay of the FMU's reference case."""
    if not fmu.is_file():
        return [Problem(name, f"FMU {fmu} is not built (run `tcpa-fmi build`)")]
    try:
        problems = [Problem(name, f"model description: {p}") for p in validate_fmu(str(fmu))]
    except Exception as exc:
        return [Problem(name, f"FMU fails to load: {exc}")]
    reference, found = _read_reference(folder / f"{name}_ref.csv", name)
    problems += found
    opt_path = folder / f"{name}_ref.opt"
    try:
        opt = read_opt(opt_path)
    except (OSError, ValueError) as exc:
        return problems + [Problem(name, f"options file {opt_path}: {exc}")]
    if reference is None:
        return problems
    inputs = None
    if (folder / f"{name}_in.csv").is_file():
        inputs, found = _read_reference(folder / f"{name}_in.csv", name)
        problems += found
    try:
        result = simulate_reference_case(fmu, inputs, opt, float(reference["time"][1] - reference["time"][0]))
    except Exception as exc:
        return problems + [Problem(name, f"simulation failed: {exc}")]
    return problems + compare(name, result, reference)


def decimate(result: np.ndarray) -> np.ndarray:
    """Every SCENARIO_DECIMATION-th row, and the last."""
    keep = np.arange(0, len(result), SCENARIO_DECIMATION)
    if keep[-1] != len(result) - 1:
        keep = np.append(keep, len(result) - 1)
    return result[keep]


def scenario_results(scenario, fmu_dir: Path, on_case: Callable | None = None):
    """(case, decimated result) for every case of a scenario, co-simulated with the master."""
    from tcpa_fmi.orchestration.master import Master

    with Master(scenario, fmu_dir) as master:
        for case in scenario.cases():
            yield case, decimate(master.run_case(case))
            if on_case is not None:
                on_case(case)


def write_scenario_reference(scenario, fmu_dir: Path, root: Path = REFERENCE_RESULTS,
                             on_case: Callable | None = None) -> list[Path]:
    """Write the decimated reference results of every case of ``scenario``."""
    written = []
    for case, result in scenario_results(scenario, fmu_dir, on_case):
        path = root / scenario.id / f"{case.name}.csv"
        write_case_csv(path, result)
        written.append(path)
    return written


def check_scenario(scenario, fmu_dir: Path, root: Path = REFERENCE_RESULTS,
                   on_case: Callable | None = None) -> list[Problem]:
    """Replay every case of ``scenario`` and compare it with its committed reference."""
    from tcpa_fmi.orchestration.errors import MissingFmuError, ScenarioError, SimulationError

    problems = []
    try:
        for case, result in scenario_results(scenario, fmu_dir, on_case):
            subject = f"{scenario.id}/{case.name}"
            reference, found = _read_reference(root / scenario.id / f"{case.name}.csv", subject)
            problems += found
            if reference is not None:
                problems += compare(subject, result, reference)
    except (MissingFmuError, ScenarioError, SimulationError) as exc:
        problems.append(Problem(scenario.id, f"cannot run: {exc}"))
    return problems


def fmu_names(sources: Path) -> list[str]:
    """Names of the FMU source folders."""
    from tcpa_fmi.fmu.build import fmu_sources

    return [s.name for s in fmu_sources(sources)]
