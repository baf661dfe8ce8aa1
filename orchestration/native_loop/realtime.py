"""``tcpa-fmi run --realtime``: the C loop paced to the wall clock, and the lateness of every point measured.

Point k of a case starts at its absolute deadline ``epoch + k h / rtf`` on ``CLOCK_MONOTONIC``
(``clock_nanosleep(TIMER_ABSTIME)`` in ``paced.c``; the deadline is computed from k, so the pacing does not drift),
``epoch`` the start of the case's first point.  Each point is ``cosim_run`` of that one point, the unpaced loop's
own code: the rows are bit-identical to an unpaced run's.  The lateness of point k is how late it started after
its deadline; a point later than one period (``h / rtf``) is an overrun: the loop fell a whole step behind.

``priority=True`` asks for ``SCHED_FIFO`` (priority :data:`FIFO_PRIORITY`) for the running thread and
``mlockall(MCL_CURRENT | MCL_FUTURE)``; where the system refuses (no ``CAP_SYS_NICE`` / ``RLIMIT_RTPRIO``, no
``CAP_IPC_LOCK`` / ``RLIMIT_MEMLOCK``, not Linux) the run goes on with default scheduling and says so
(:attr:`RealtimeRun.scheduling`).  The previous policy is restored after the run.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.orchestration.native_loop import CALLS, LoopFailure, NativeSegments, _Failure, load_library

logger = logging.getLogger(__name__)

FIFO_PRIORITY = 80
"""The SCHED_FIFO priority asked for (1 .. 99)."""


class RealtimeError(TcpaFmiError, RuntimeError):
    """Pacing is not available here (the platform has no absolute-deadline sleep)."""

    exit_code = EXIT_FAILED


class RealtimeOptionError(TcpaFmiError, ValueError):
    """A bad ``--rtf``."""


def paced_library() -> ctypes.CDLL:
    """The loop library with ``cosim_run_paced`` and ``cosim_clock_ns`` declared."""
    library = load_library()
    paced = library.cosim_run_paced
    paced.argtypes = [ctypes.c_void_p, ctypes.c_longlong, ctypes.c_longlong, ctypes.c_longlong, ctypes.c_void_p,
                      ctypes.c_size_t, ctypes.c_void_p, ctypes.POINTER(_Failure), ctypes.c_longlong, ctypes.c_double,
                      ctypes.c_void_p]
    paced.restype = ctypes.c_int
    library.cosim_clock_ns.restype = ctypes.c_longlong
    return library


class Pacer:
    """The deadlines of one case: its epoch (set at point 0), the period [ns] and the lateness of each point [ns]."""

    def __init__(self, library: ctypes.CDLL, period_ns: float):
        self.library, self.period_ns = library, period_ns
        self.epoch_ns: int | None = None
        self.lateness_ns = np.zeros(0, dtype=np.int64)

    def begin(self, n_points: int) -> None:
        self.epoch_ns = None
        self.lateness_ns = np.zeros(n_points, dtype=np.int64)


class PacedSegments(NativeSegments):
    """:class:`~tcpa_fmi.orchestration.native_loop.NativeSegments` whose points start at their deadlines."""

    def __init__(self, library: ctypes.CDLL, bound, pacer: Pacer):
        super().__init__(library, bound)
        self._paced = library.cosim_run_paced
        self._pacer = pacer

    def __call__(self, k_begin: int, k_end: int, n_steps: int, rows: np.ndarray) -> LoopFailure | None:
        pacer = self._pacer
        width = self._bound.width
        if rows.dtype != np.float64 or not rows.flags.c_contiguous or rows.shape != (n_steps + 1, width):
            raise ValueError(f"rows must be a C-contiguous float64 array of shape {(n_steps + 1, width)}")
        if len(pacer.lateness_ns) != n_steps + 1:
            pacer.begin(n_steps + 1)
        if pacer.epoch_ns is None:
            pacer.epoch_ns = int(pacer.library.cosim_clock_ns())
        failure = _Failure()
        status = self._paced(ctypes.byref(self._plan), k_begin, k_end, n_steps, ctypes.addressof(self._bound.record),
                             width, rows.ctypes.data, ctypes.byref(failure), pacer.epoch_ns, pacer.period_ns,
                             pacer.lateness_ns.ctypes.data)
        if status < 0:
            raise RealtimeError(f"real-time pacing is not available on {sys.platform} (no clock_nanosleep)")
        if status > 1:
            return LoopFailure(failure.component, CALLS[failure.call], failure.k, failure.status)
        return None


def paced_master_class():
    """:class:`~tcpa_fmi.orchestration.master.Master` whose C loop is paced by its ``pacer``."""
    from tcpa_fmi.orchestration.master import Master

    class PacedMaster(Master):
        pacer: Pacer | None = None

        def _segments(self, plan):
            bound, _ = super()._segments(plan)
            return bound, PacedSegments(self.pacer.library, bound, self.pacer)

    return PacedMaster


def lateness_summary(lateness_ns: np.ndarray, period_ns: float) -> dict[str, float]:
    """``points``, ``p50``, ``p99``, ``max`` [s] and ``overruns`` (points later than one period)."""
    late = np.asarray(lateness_ns, dtype=np.float64) * 1e-9
    return {"points": int(len(late)), "p50": float(np.median(late)), "p99": float(np.percentile(late, 99)),
            "max": float(late.max()), "overruns": int(np.count_nonzero(lateness_ns > period_ns))}


@dataclass
class Scheduling:
    """What ``priority`` obtained: the policy in effect and, where refused, why."""

    policy: str = "default (SCHED_OTHER)"
    locked: bool = False
    messages: list[str] = field(default_factory=list)


def ask_priority() -> tuple[Scheduling, Any]:
    """SCHED_FIFO and mlockall where the system allows them; the outcome and the state to restore."""
    got = Scheduling()
    previous = None
    if not hasattr(os, "sched_setscheduler"):
        got.messages.append(f"SCHED_FIFO is not available on {sys.platform}: default scheduling")
        return got, previous
    try:
        previous = (os.sched_getscheduler(0), os.sched_getparam(0))
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(FIFO_PRIORITY))
        got.policy = f"SCHED_FIFO priority {FIFO_PRIORITY}"
    except OSError as exc:
        previous = None
        got.messages.append(f"SCHED_FIFO refused ({exc.strerror}: needs CAP_SYS_NICE or an RLIMIT_RTPRIO of "
                            f"{FIFO_PRIORITY}, e.g. `sudo setcap cap_sys_nice+ep $(readlink -f $(which python))` "
                            "or a limits.conf rtprio entry): default scheduling")
    libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
    if libc.mlockall(1 | 2) == 0:  # MCL_CURRENT | MCL_FUTURE
        got.locked = True
    else:
        got.messages.append(f"mlockall refused ({os.strerror(ctypes.get_errno())}: needs CAP_IPC_LOCK or a larger "
                            "RLIMIT_MEMLOCK): memory not locked")
    return got, previous


def restore_priority(got: Scheduling, previous) -> None:
    """Undo :func:`ask_priority`."""
    if previous is not None:
        try:
            os.sched_setscheduler(0, previous[0], previous[1])
        except OSError as exc:
            logger.warning("could not restore the scheduling policy: %s", exc)
    if got.locked:
        ctypes.CDLL(ctypes.util.find_library("c") or None).munlockall()


@dataclass(frozen=True)
class RealtimeCase:
    """One paced case: its result, the lateness of its points, its wall time [s]."""

    case: str
    result: np.ndarray
    lateness: dict[str, float]
    wall: float
    simulated: float
    """Its simulated horizon [s]."""


@dataclass(frozen=True)
class RealtimeRun:
    """What :func:`run_realtime` produced."""

    scenario: Any
    rtf: float
    scheduling: Scheduling
    cases: list[RealtimeCase]
    out_dir: Path | None
    files: list[Path]


def run_realtime(scenario, *, cases: Sequence[str] | None = None, set: Mapping[str, Any] | None = None,
                 presets: Mapping[str, str | Path] | None = None, out: str | Path | None = None,
                 fmu_dir: str | Path | None = None, rtf: float = 1.0, priority: bool = False,
                 stop_time: float | None = None, figures: bool = True, master_class=None) -> RealtimeRun:
    """Run a scenario's cases on the native FMUs, each point at its wall-clock deadline.

    Parameters
    ----------
    scenario : str, Path or Scenario
    cases, set, presets, fmu_dir
        As for :func:`tcpa_fmi.orchestration.api.run`.
    out : str or Path, optional
        Results root: ``out/<id>/<case>.csv`` and ``metrics.json`` as ``run`` writes them, after every case ran.
    rtf : float
        Real-time factor: simulated seconds per wall-clock second (1: real time; 2: twice as fast).
    priority : bool
        Ask for SCHED_FIFO and locked memory (see the module).
    stop_time : float, optional
        [s], a shorter horizon than the scenario's.
    master_class : type, optional
        A subclass of the paced master (the tests slow a component down through it).

    Raises
    ------
    RealtimeOptionError
        ``rtf`` not a positive finite number.
    RealtimeError
        No pacing on this platform.
    """
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.results import write_scenario_results
    from tcpa_fmi.orchestration.runner import select_cases

    if not (isinstance(rtf, (int, float)) and np.isfinite(rtf) and rtf > 0):
        raise RealtimeOptionError(f"--rtf {rtf!r}: must be a positive number (simulated seconds per wall second)")
    loaded = api._scenario(scenario)
    overrides, chosen = api._options(set, presets)
    folder = api._ensure_built(loaded, "native", None if fmu_dir is None else Path(fmu_dir))
    selected = select_cases(loaded, cases)
    library = paced_library()
    pacer = Pacer(library, loaded.step_size / rtf * 1e9)
    Master = master_class or paced_master_class()
    done: list[RealtimeCase] = []
    got, previous = ask_priority() if priority else (Scheduling(), None)
    for message in got.messages:
        logger.warning("%s", message)
    try:
        with Master(loaded, folder, overrides, chosen) as master:
            master.pacer = pacer
            for case in selected:
                pacer.begin(0)
                begin = time.perf_counter()
                result = master.run_case(case, stop_time)
                wall = time.perf_counter() - begin
                done.append(RealtimeCase(case.name, result, lateness_summary(pacer.lateness_ns, pacer.period_ns),
                                         wall, float(result["time"][-1] - result["time"][0])))
    finally:
        if priority:
            restore_priority(got, previous)
    files: list[Path] = []
    target = None
    if out is not None:
        target, files = write_scenario_results(
            loaded, selected, {c.case: c.result for c in done}, Path(out),
            whole_horizon=stop_time is None or stop_time == loaded.stop_time, figures=figures)
    return RealtimeRun(loaded, float(rtf), got, done, target, files)


def lateness_table(run: RealtimeRun) -> str:
    """The lateness of each case's points as a Markdown table [ms]."""
    lines = [f"{run.scenario.id} at rtf {run.rtf:g}, {run.scheduling.policy}"
             f"{', memory locked' if run.scheduling.locked else ''}; lateness of each point's start [ms]:",
             "| case | points | wall [s] | simulated [s] | p50 | p99 | max | overruns (> 1 step) |",
             "|---|---|---|---|---|---|---|---|"]
    for c in run.cases:
        t = c.lateness
        lines.append(f"| {c.case} | {t['points']} | {c.wall:.3f} | {c.simulated:g} | {1e3 * t['p50']:.3f} | "
                     f"{1e3 * t['p99']:.3f} | {1e3 * t['max']:.3f} | {t['overruns']} |")
    return "\n".join(lines)
