"""``tcpa-fmi validate --fmu-file``: check any FMU against a reference in the FMI Cross-Check layout.

:func:`validate_fmu_file` takes an FMU from anywhere (a user's own, exported by any tool) and

1. unpacks it into a private temporary folder, refusing entries with absolute or drive paths, backslashes,
   ``..`` components or links (:func:`safe_extract`; FMPy's own extraction lets ``..`` through to
   :mod:`zipfile`, which silently rewrites such a name instead of refusing it);
2. reads its ``modelDescription.xml`` and reports FMPy's checks of it (:func:`fmpy.validation.validate_fmu`:
   schema, names, model structure, start values, units) as problems;
3. finds the binary of this platform for the interface asked for (``cs`` or ``me``; default: co-simulation
   where the FMU has it) and simulates the FMU with :func:`fmpy.simulate_fmu` (model exchange: CVODE) in a
   separate process whose working folder is the private one, so that an FMU that crashes takes only that
   process with it, and whatever it writes lands in the folder removed afterwards;
4. compares every column of the reference with FMPy's band (:func:`fmpy.util.validate_signal`): by default
   FMPy's own band (10 % of the signal's range wide and 20 of 1000 samples long), with ``tolerance=T`` a band
   ``T`` times each signal's range high and one sample long;
5. optionally writes a JUnit XML report (:mod:`junitparser`), one test case per signal plus one for the FMU's
   checks and its simulation, atomically.

The Cross-Check layout: ``X_ref.csv`` (time and the signals), ``X_in.csv`` (time and inputs) and ``X_ref.opt``
(``StartTime, 0.0`` lines: StartTime, StopTime, StepSize, RelTol) beside ``X.fmu`` are used when they exist and
no other file is given; without options, the FMU's DefaultExperiment.  An FMU that ends the simulation before
the stop time (``terminateSimulation``) is compared over the time it ran, and the result says so.

Problems with the FMU's outputs are returned (the CLI exits 1); input that cannot be used (a missing or
unreadable file, an unsafe archive, no binary for this platform) raises :class:`FmuFileError` (exit 2) before
anything is written.
"""

from __future__ import annotations

import difflib
import logging
import math
import os
import re
import stat
import tempfile
import zipfile
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from tcpa_fmi.errors import TcpaFmiError
from tcpa_fmi.files import atomic_path

logger = logging.getLogger(__name__)

__all__ = ["FmuFileError", "MissingBinaryError", "Problem", "FmuValidation", "validate_fmu_file", "safe_extract",
           "INTERFACES"]

INTERFACES = {"cs": "CoSimulation", "me": "ModelExchange"}
"""``--interface`` values and FMPy's names for them."""
INTERFACE_NAMES = {"cs": "co-simulation", "me": "model exchange"}
FMPY_BAND = {"num": 1000, "dx": 20, "dy": 0.1}
"""FMPy's default band of :func:`fmpy.util.validate_signal` (the FMI Cross-Check's)."""
END_SLACK = 1e-9
"""Relative slack [of the horizon] below which a result's last time counts as the stop time."""


class FmuFileError(TcpaFmiError, ValueError):
    """An FMU or one of its reference files cannot be used; the message names the file (and the entry, field or
    value)."""


class MissingBinaryError(FmuFileError):
    """The FMU has no binary for this platform; the message names the platforms it has."""


@dataclass(frozen=True)
class Problem:
    """One failed check of an FMU: the FMU file, the signal ('' for the FMU as a whole), what failed, when.

    Attributes
    ----------
    fmu : str
        The FMU's file name.
    message : str
        What failed.
    signal : str
        The reference column, or '' for the FMU's checks and its simulation.
    time : float or None
        Time of the first sample outside the band [s].
    """

    fmu: str
    message: str
    signal: str = ""
    time: float | None = None

    def __str__(self) -> str:
        where = f"{self.fmu} {self.signal}" if self.signal else self.fmu
        when = f" (first at t = {self.time:.6g} s)" if self.time is not None else ""
        return f"{where}: {self.message}{when}"


@dataclass
class FmuValidation:
    """What :func:`validate_fmu_file` found.

    Attributes
    ----------
    fmu : Path
        The FMU file.
    interface : str
        ``"cs"`` or ``"me"``, the interface simulated.
    problems : list of Problem
        Every failed check; empty when the FMU passed.
    signals : list of str
        The reference columns compared.
    stop_time : float or None
        The stop time asked for [s] (None: no simulation).
    ended_at : float or None
        The time the FMU ended the simulation at [s], when it did so before ``stop_time``.
    notes : list of str
        What the user should know besides the problems (an early end, no reference found).
    """

    fmu: Path
    interface: str
    problems: list[Problem] = field(default_factory=list)
    signals: list[str] = field(default_factory=list)
    stop_time: float | None = None
    ended_at: float | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Whether every check passed."""
        return not self.problems


def safe_extract(fmu: Path, folder: Path) -> None:
    """Unpack the zip ``fmu`` into ``folder``, refusing any entry that could land outside it.

    Raises
    ------
    FmuFileError
        For an entry with an absolute or drive path, a backslash, a ``..`` component, a control character or a
        link (naming the entry), or a file that is not a zip archive.
    """
    try:
        archive = zipfile.ZipFile(fmu)
    except (zipfile.BadZipFile, OSError) as exc:
        raise FmuFileError(f"{fmu}: not an FMU (a zip archive): {exc}") from None
    root = folder.resolve()
    with archive:
        for info in archive.infolist():
            name = info.filename
            parts = name.split("/")
            reason = None
            if name.startswith("/") or re.match(r"^[A-Za-z]:", name):
                reason = "an absolute path"
            elif "\\" in name:
                reason = "a backslash (FMI archives use forward slashes)"
            elif ".." in parts:
                reason = "a '..' component, which leads out of the FMU's folder"
            elif any(ord(c) < 32 for c in name):
                reason = "a control character"
            elif stat.S_ISLNK(info.external_attr >> 16):
                reason = "a symbolic link"
            target = (root / name).resolve()
            if reason is None and target != root and root not in target.parents:
                reason = "a path outside the FMU's folder"
            if reason:
                raise FmuFileError(f"{fmu}: entry {name!r} has {reason}: refused")
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            with archive.open(info) as source, open(target, "wb") as sink:
                while chunk := source.read(1 << 20):
                    sink.write(chunk)


def _read_description(fmu: Path, folder: Path):
    from fmpy import read_model_description

    if not (folder / "modelDescription.xml").is_file():
        raise FmuFileError(f"{fmu}: no modelDescription.xml in the archive")
    try:
        return read_model_description(str(folder), validate=False)
    except Exception as exc:  # lxml, FMPy and KeyError/ValueError for malformed attributes
        raise FmuFileError(f"{fmu}: modelDescription.xml is malformed: {exc}") from None


def _interface(fmu: Path, md, interface: str | None) -> str:
    has = {"cs": md.coSimulation is not None, "me": md.modelExchange is not None}
    offered = [INTERFACE_NAMES[k] for k, v in has.items() if v] or ["none"]
    if interface is None:
        interface = "cs" if has["cs"] else "me"
    if interface not in INTERFACES:
        raise FmuFileError(f"--interface {interface!r}: not one of {', '.join(INTERFACES)}")
    if not has[interface]:
        raise FmuFileError(f"{fmu}: has no {INTERFACE_NAMES[interface]} interface (it has: {', '.join(offered)})")
    return interface


def _check_binary(fmu: Path, folder: Path, md, interface: str) -> None:
    import fmpy

    identifier = (md.coSimulation if interface == "cs" else md.modelExchange).modelIdentifier
    host = fmpy.platform_tuple if md.fmiVersion.startswith("3") else fmpy.platform
    binary = folder / "binaries" / host / f"{identifier}{fmpy.sharedLibraryExtension}"
    if binary.is_file():
        return
    binaries = folder / "binaries"
    present = sorted(p.name for p in binaries.iterdir() if p.is_dir() and any(p.iterdir())) if binaries.is_dir() else []
    has = ", ".join(present) if present else "none"
    raise MissingBinaryError(f"{fmu}: no binary for this platform ({host}: binaries/{host}/{binary.name}); "
                             f"the FMU has binaries for: {has}")


def read_options(path: Path) -> dict[str, float]:
    """A Cross-Check ``_ref.opt`` file: ``Key, value`` lines (StartTime, StopTime, StepSize, RelTol).

    Raises
    ------
    FmuFileError
        Naming the file, the line and the value, for a line that is not ``Key, number``.
    """
    if not path.is_file():
        raise FmuFileError(f"{path}: options file not found")
    values = {}
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        key, comma, text = line.partition(",")
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not comma or not math.isfinite(value):
            raise FmuFileError(f"{path}: line {number} {line.strip()!r} is not 'Key, number'")
        values[key.strip()] = value
    return values


def read_signals(path: Path, what: str) -> np.ndarray:
    """A Cross-Check CSV (``time`` first, one column per variable, time not decreasing) as a structured array.

    Raises
    ------
    FmuFileError
        Naming the file and what is wrong with it.
    """
    from fmpy.util import read_csv

    if not path.is_file():
        raise FmuFileError(f"{path}: {what} file not found")
    try:
        data = read_csv(str(path))
    except Exception as exc:  # FMPy raises several types for malformed CSVs
        raise FmuFileError(f"{path}: {what} file is unreadable: {exc}") from None
    if data.dtype.names is None or data.dtype.names[0] != "time" or data.size < 1:
        raise FmuFileError(f"{path}: {what} file has no 'time' column first, or no rows")
    times = np.asarray(data["time"], dtype=float)
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise FmuFileError(f"{path}: {what} file: its time column is not finite and non-decreasing")
    return data


def _closest(name: str, names: list[str]) -> str:
    close = difflib.get_close_matches(name, names, n=3)
    return f" (closest: {', '.join(close)})" if close else ""


def _beside(fmu: Path, suffix: str, given) -> Path | None:
    if given is not None:
        return Path(given)
    candidate = fmu.with_name(fmu.stem + suffix)
    return candidate if candidate.is_file() else None


def _simulate(folder: str, workdir: str, kwargs: dict):
    """Run in the child process: FMPy's simulation of the unpacked FMU ``folder``, from ``workdir``."""
    os.chdir(workdir)  # whatever the FMU writes lands in the private folder
    from fmpy import simulate_fmu

    try:
        return simulate_fmu(folder, **kwargs), None
    except Exception as exc:  # the FMU's failure, reported as a problem
        return None, f"{type(exc).__name__}: {exc}"


def _run_isolated(folder: Path, workdir: Path, kwargs: dict, timeout: float | None):
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        future = pool.submit(_simulate, str(folder), str(workdir), kwargs)
        try:
            return future.result(timeout=timeout)
        except BrokenProcessPool:
            return None, "the FMU crashed the simulation process"
        except TimeoutError:
            for process in list(getattr(pool, "_processes", {}).values()):
                process.kill()  # our own child, by its handle
            return None, f"the simulation did not end within {timeout} s"


def _band(t, y, t_ref, y_ref, tolerance: float | None):
    from fmpy.util import validate_signal

    if tolerance is None:
        band = FMPY_BAND
    else:
        band = {"num": max(int(t_ref.size), 2), "dx": 1, "dy": tolerance}
    _, _, _, outside = validate_signal(t, y, t_ref.copy(), y_ref, **band)
    return np.flatnonzero(np.asarray(outside, dtype=bool))


def compare_signals(fmu_name: str, result: np.ndarray, reference: np.ndarray, tolerance: float | None,
                    until: float | None = None, known: list[str] | None = None) -> list[Problem]:
    """One problem per reference column outside its band around the result (or missing from it).

    Parameters
    ----------
    fmu_name : str
        Names the FMU in the problems.
    result, reference : numpy.ndarray
        Structured arrays with ``time`` [s] first.
    tolerance : float or None
        Band half-height as a fraction of each reference signal's range; None: FMPy's default band.
    until : float or None
        Compare the reference only up to this time [s] (the FMU ended the simulation there).
    known : list of str, optional
        The FMU's variable names, for the closest names of a column that is none of them (default: the result's).
    """
    problems = []
    t_ref = np.asarray(reference["time"], dtype=float)
    keep = np.ones(t_ref.shape, dtype=bool) if until is None else t_ref <= until * (1 + END_SLACK) + END_SLACK
    t = np.asarray(result["time"], dtype=float)
    for name in reference.dtype.names[1:]:
        if name not in result.dtype.names:
            names = known if known is not None else list(result.dtype.names[1:])
            problems.append(Problem(fmu_name, "not a variable of the FMU" + _closest(name, names), name))
            continue
        y_ref = np.asarray(reference[name], dtype=float)[keep]
        y = np.asarray(result[name])
        y = y.astype(float) if y.dtype.kind == "f" else y.astype(np.int64)
        if not np.all(np.isfinite(y.astype(float))):
            k = int(np.flatnonzero(~np.isfinite(y.astype(float)))[0])
            problems.append(Problem(fmu_name, "is not finite", name, float(t[k])))
            continue
        if y_ref.size < 2:
            problems.append(Problem(fmu_name, "has fewer than 2 reference samples in the time the FMU ran", name))
            continue
        outside = _band(t, y, t_ref[keep], y_ref, tolerance)
        if outside.size:
            k = int(outside[0])
            deviation = abs(float(y[k]) - float(np.interp(t[k], t_ref[keep], y_ref)))
            span = float(np.ptp(y_ref))
            band = "FMPy's default band" if tolerance is None else f"the band of {tolerance:g} of its range"
            problems.append(Problem(fmu_name, f"{outside.size} of {t.size} samples outside {band} "
                                    f"(deviation {deviation:.3g}, range {span:.3g})", name, float(t[k])))
    return problems


def _junit(path: Path, report: FmuValidation, checks: list[Problem], simulation: list[Problem]) -> None:
    from junitparser import Failure, JUnitXml, TestCase, TestSuite

    suite = TestSuite(f"tcpa-fmi validate {report.fmu.name}")
    classname = report.fmu.stem
    for title, found in (("modelDescription", checks), ("simulation", simulation)):
        case = TestCase(title, classname)
        if found:
            case.result = [Failure("; ".join(p.message for p in found))]
        suite.add_testcase(case)
    for signal in report.signals:
        case = TestCase(signal, classname)
        found = [p for p in report.problems if p.signal == signal]
        if found:
            case.result = [Failure(str(found[0]))]
        suite.add_testcase(case)
    suite.update_statistics()
    xml = JUnitXml()
    xml.add_testsuite(suite)
    xml.update_statistics()
    with atomic_path(path) as partial:
        xml.write(str(partial), pretty=True)


def validate_fmu_file(fmu: str | Path, reference: str | Path | None = None, input: str | Path | None = None,
                      options: str | Path | None = None, interface: str | None = None,
                      tolerance: float | None = None, junit: str | Path | None = None,
                      timeout: float | None = None) -> FmuValidation:
    """Check the FMU file ``fmu``, simulate it and compare it with a reference (FMI Cross-Check layout).

    Parameters
    ----------
    fmu : str or Path
        Any FMU (FMI 1.0, 2.0 or 3.0) with a binary for this platform.
    reference : str or Path, optional
        Reference CSV (``time`` and one column per variable); default ``<stem>_ref.csv`` beside the FMU, if any.
    input : str or Path, optional
        Input CSV; default ``<stem>_in.csv`` beside the FMU, if any.
    options : str or Path, optional
        Cross-Check options (StartTime, StopTime, StepSize, RelTol); default ``<stem>_ref.opt`` beside the FMU,
        if any, else the FMU's DefaultExperiment.
    interface : {"cs", "me"}, optional
        Default: co-simulation where the FMU has it, else model exchange (CVODE).
    tolerance : float, optional
        Band half-height as a fraction of each signal's range (e.g. 0.002); default: FMPy's band (about 0.1).
    junit : str or Path, optional
        Write a JUnit XML report here (one test case per signal, one for the FMU's checks, one for its run).
    timeout : float, optional
        Wall-clock limit of the simulation [s].

    Returns
    -------
    FmuValidation
        The problems (empty: passed), the signals compared, the notes.

    Raises
    ------
    FmuFileError
        For input that cannot be used (nothing is written then); :class:`MissingBinaryError` when the FMU has
        no binary for this platform.
    """
    fmu = Path(fmu)
    if not fmu.is_file():
        raise FmuFileError(f"{fmu}: FMU file not found")
    if tolerance is not None and not (math.isfinite(tolerance) and 0 < tolerance < 1):
        raise FmuFileError(f"--tolerance {tolerance!r}: must be a fraction of the range in (0, 1)")
    reference_path = _beside(fmu, "_ref.csv", reference)
    input_path = _beside(fmu, "_in.csv", input)
    options_path = _beside(fmu, "_ref.opt", options)
    ref = read_signals(reference_path, "reference") if reference_path else None
    inputs = read_signals(input_path, "input") if input_path else None
    opts = read_options(options_path) if options_path else {}
    with tempfile.TemporaryDirectory(prefix="tcpa-fmi-fmu-") as private:  # mode 0700, removed afterwards
        folder, workdir = Path(private) / "fmu", Path(private) / "work"
        folder.mkdir()
        workdir.mkdir()
        safe_extract(fmu, folder)
        md = _read_description(fmu, folder)
        chosen = _interface(fmu, md, interface)
        _check_binary(fmu, folder, md, chosen)
        from fmpy.validation import validate_fmu

        report = FmuValidation(fmu, chosen)
        checks = [Problem(fmu.name, f"modelDescription.xml: {p}") for p in validate_fmu(str(folder))]
        variables = {v.name: v for v in md.modelVariables}
        if inputs is not None:
            inputs_known = [v.name for v in md.modelVariables if v.causality == "input"]
            for name in inputs.dtype.names[1:]:
                if name not in inputs_known:
                    raise FmuFileError(f"{input_path}: column {name!r} is not an input of {fmu.name}"
                                       + _closest(name, inputs_known))
        experiment = md.defaultExperiment
        start = opts.get("StartTime", experiment.startTime if experiment and experiment.startTime else 0.0)
        stop = opts.get("StopTime", experiment.stopTime if experiment and experiment.stopTime else None)
        step = opts.get("StepSize", experiment.stepSize if experiment and experiment.stepSize else None)
        start, stop = float(start), float(stop) if stop is not None else float(start) + 1.0
        step = float(step) if step is not None else None
        if not stop > start or (step is not None and not step > 0):
            raise FmuFileError(f"{options_path or fmu}: StartTime {start}, StopTime {stop}, StepSize {step}: "
                               "need StopTime > StartTime and StepSize > 0")
        report.stop_time = stop
        recorded = [n for n in (ref.dtype.names[1:] if ref is not None else ()) if n in variables]
        if ref is None:
            recorded = [v.name for v in md.modelVariables if v.causality == "output"]
            report.notes.append(f"no reference for {fmu.name} (looked for {fmu.stem}_ref.csv): simulated only")
        kwargs = {"fmi_type": INTERFACES[chosen], "start_time": start, "stop_time": stop, "output": recorded,
                  "input": inputs, "validate": False}
        if step is not None:
            kwargs["output_interval"] = step
            if chosen == "me":
                kwargs["step_size"] = step
        if "RelTol" in opts:
            kwargs["relative_tolerance"] = opts["RelTol"]
        result, failure = _run_isolated(folder, workdir, kwargs, timeout)
    simulation = [Problem(fmu.name, f"simulation failed: {failure}")] if failure else []
    report.problems = checks + simulation
    if ref is not None:
        report.signals = list(ref.dtype.names[1:])
    if result is not None and ref is not None:
        ended = float(result["time"][-1])
        until = None
        if ended < stop - END_SLACK * (stop - start):
            report.ended_at = until = ended
            report.notes.append(f"{fmu.name} ended the simulation at t = {ended:g} s, before the stop time "
                                f"{stop:g} s: compared over [{start:g}, {ended:g}] s")
        report.problems += compare_signals(fmu.name, result, ref, tolerance, until, known=list(variables))
    elif ref is not None:
        report.problems += [Problem(fmu.name, "not compared: the simulation failed", s) for s in report.signals]
    for note in report.notes:
        logger.info("%s", note)
    if junit is not None:
        _junit(Path(junit), report, checks, simulation)
    return report
