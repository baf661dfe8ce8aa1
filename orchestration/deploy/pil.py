"""Processor-in-the-loop: one component of a scenario on an emulated Cortex-M board, the others on the host.

``tcpa-fmi pil SCENARIO --component controller --target cortex-m7``: for each case, the component's model is
deployed with the case's parameter values baked in (:func:`~tcpa_fmi.orchestration.deploy.package.deploy`),
linked with ``pil_board.c`` and booted on QEMU's MPS2 board (:data:`~.target.TARGETS`), its UART0 on a Unix
socket the host listens on (``-chardev socket`` / ``-serial chardev:``).  The host runs the scenario in the
master's Python loop (:func:`tcpa_fmi.orchestration.native_loop.python_segment`, the oracle of the C loop, the
same calls in the same order) on the host's FMUs, with the component's three FMI calls answered by the board:

- its state-only outputs at t_k: the outputs the board sent after the previous step (``'T'``; an ``'O'`` frame
  at k = 0);
- its feedthrough outputs at t_k (after its inputs were set): one ``'S'`` frame, the inputs out, the outputs
  at t_k back, the board's state advanced to t_k + h, as the FMU's GetReal then DoStep compute them;
- its DoStep: nothing more to do (a step not yet sent, when the loop reads no feedthrough output, is sent here).

Every frame carries the point k as its sequence number and a CRC-16/CCITT-FALSE (``pil_board.c`` holds the
format).  A board that does not answer within ``timeout``, a frame with a bad checksum, size or sequence number,
an error code of the model, a board that boots again (a reset) or an emulator that exits is a :class:`PilError`
naming the case and the point; the results are written only after every case ran (each file atomically), so a
failed run leaves none.  Values cross as the bits of IEEE doubles: the results equal ``tcpa-fmi run``'s bit for
bit where the model on the board computes what the FMU computes (``tests/orchestration/test_deploy.py``).
"""

from __future__ import annotations

import binascii
import logging
import math
import shutil
import socket
import struct
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.fmu.build import load_interface
from tcpa_fmi.locations import fmu_sources_dir
from tcpa_fmi.orchestration.deploy.package import DEPLOYABLE, deploy
from tcpa_fmi.orchestration.deploy.qemu import QEMU, EmulatorError
from tcpa_fmi.orchestration.deploy.target import TARGETS, build_image

logger = logging.getLogger(__name__)

HERE = Path(__file__).resolve().parent
BOARD_DRIVER = HERE / "pil_board.c"
SYNC = b"\xa5\x5a"
HEADER = struct.Struct("<BIB")
"""type, sequence number, count of doubles."""
BOOT_TIMEOUT = 20.0
"""Seconds the emulator may take to connect and send its hello."""


class PilError(TcpaFmiError, RuntimeError):
    """A processor-in-the-loop run failed: the case, the point and what the board did (or did not) answer."""

    exit_code = EXIT_FAILED


class BoardTimeoutError(PilError, TimeoutError):
    """The board did not answer within the timeout."""


class BadFrameError(PilError):
    """A frame with a bad checksum, size, type or sequence number."""


class TargetResetError(PilError):
    """The board booted again in the middle of a run."""


class BoardClosedError(PilError):
    """The emulator closed the connection (it exited or was killed)."""


class PilRequestError(TcpaFmiError, ValueError):
    """A PIL request that cannot be met: an unknown component, a model that cannot be deployed, an event on it."""


def frame(type_: int, seq: int, values: Sequence[float] = ()) -> bytes:
    """One frame: sync, type, sequence number, count, the doubles, CRC-16/CCITT-FALSE of all but the sync."""
    body = HEADER.pack(type_, seq, len(values)) + struct.pack(f"<{len(values)}d", *values)
    return SYNC + body + struct.pack("<H", binascii.crc_hqx(body, 0xFFFF))


@dataclass
class RoundTrips:
    """Round-trip times of the frames of one case [s]."""

    times: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float]:
        """``steps``, ``median``, ``p99`` and ``max`` [s] (the median and p99 of numpy's linear interpolation)."""
        t = np.asarray(self.times)
        if not len(t):
            return {"steps": 0, "median": float("nan"), "p99": float("nan"), "max": float("nan")}
        return {"steps": len(t), "median": float(np.median(t)), "p99": float(np.percentile(t, 99)),
                "max": float(t.max())}


class Board:
    """One image on QEMU's emulated board, its UART0 connected to this process.

    Parameters
    ----------
    image : Path
        The ELF image (``pil_board.c`` linked with a package).
    target : str
        A Cortex-M of :data:`TARGETS`.
    timeout : float
        [s] for each answer.
    label : str
        Names the run in messages (scenario and case).
    """

    def __init__(self, image: Path, target: str, timeout: float, label: str):
        self.image, self.target, self.timeout, self.label = image, TARGETS[target], timeout, label
        self.trips = RoundTrips()
        self._buffer = b""
        self._tmp = tempfile.TemporaryDirectory(prefix="tcpa_fmi_pil_")
        self._process: subprocess.Popen | None = None
        self._socket: socket.socket | None = None
        self.n_inputs = self.n_outputs = 0

    def start(self) -> "Board":
        """Boot the image and wait for its hello.

        Raises
        ------
        EmulatorError
            If QEMU is missing or exits before it connects.
        PilError
            If the hello does not come within :data:`BOOT_TIMEOUT` or is not a hello.
        """
        exe = shutil.which(QEMU)
        if exe is None:
            raise EmulatorError(f"{QEMU} not found (Debian: apt-get install qemu-system-arm)")
        tmp = Path(self._tmp.name)
        path = str(tmp / "uart.sock")
        server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        server.bind(path)
        server.listen(1)
        server.settimeout(0.2)
        self._stderr = open(tmp / "qemu.err", "w+b")
        self._process = subprocess.Popen(
            [exe, "-M", self.target.machine, "-display", "none", "-monitor", "none", "-nodefaults",
             "-chardev", f"socket,id=uart,path={path}", "-serial", "chardev:uart",
             "-chardev", f"file,id=semihosting,path={tmp / 'semihosting.txt'}",
             "-semihosting-config", "enable=on,target=native,chardev=semihosting", "-kernel", str(self.image)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._stderr)
        deadline = time.monotonic() + BOOT_TIMEOUT
        try:
            while self._socket is None:
                try:
                    self._socket, _ = server.accept()
                except socket.timeout:
                    if self._process.poll() is not None:
                        raise EmulatorError(f"{self.label}: {QEMU} -M {self.target.machine} exited with "
                                            f"{self._process.returncode} before connecting: {self._qemu_error()}")
                    if time.monotonic() > deadline:
                        raise BoardTimeoutError(f"{self.label}: the emulator did not connect within "
                                                f"{BOOT_TIMEOUT:g} s")
        finally:
            server.close()
        type_, _, values = self._receive(BOOT_TIMEOUT, "the board's hello")
        if type_ == ord("E"):
            raise PilError(f"{self.label}: the model's init failed on the board with code {int(values[0])}")
        if type_ != ord("H") or len(values) != 2:
            raise BadFrameError(f"{self.label}: the board's first frame is {chr(type_)!r}, not its hello")
        self.n_inputs, self.n_outputs = int(values[0]), int(values[1])
        return self

    def _qemu_error(self) -> str:
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace").strip()[-1000:] or "no message"

    def _read(self, n: int, deadline: float, what: str) -> bytes:
        while len(self._buffer) < n:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise BoardTimeoutError(f"{self.label}: {what}: no answer within {self.timeout:g} s "
                                        f"(the board stalled)")
            self._socket.settimeout(remaining)
            try:
                chunk = self._socket.recv(65536)
            except socket.timeout:
                continue
            except OSError as exc:
                chunk = b""
                logger.debug("%s: recv: %s", self.label, exc)
            if not chunk:
                code = self._process.poll() if self._process else None
                if code is None:
                    try:
                        code = self._process.wait(timeout=1.0)
                    except subprocess.TimeoutExpired:
                        code = None
                raise BoardClosedError(f"{self.label}: {what}: the board closed the connection (the emulator "
                                       f"{'is still running' if code is None else f'exited with {code}'})")
            self._buffer += chunk
        data, self._buffer = self._buffer[:n], self._buffer[n:]
        return data

    def _receive(self, timeout: float, what: str) -> tuple[int, int, tuple[float, ...]]:
        deadline = time.monotonic() + timeout
        sync = self._read(2, deadline, what)
        if sync != SYNC:
            raise BadFrameError(f"{self.label}: {what}: a frame starting with {sync.hex()}, not {SYNC.hex()}")
        head = self._read(HEADER.size, deadline, what)
        type_, seq, n = HEADER.unpack(head)
        rest = self._read(8 * n + 2, deadline, what)
        body = head + rest[:-2]
        (crc,) = struct.unpack("<H", rest[-2:])
        if crc != binascii.crc_hqx(body, 0xFFFF):
            raise BadFrameError(f"{self.label}: {what}: the board's frame has a bad checksum "
                                f"({crc:04x}, computed {binascii.crc_hqx(body, 0xFFFF):04x})")
        return type_, seq, struct.unpack(f"<{n}d", rest[:-2])

    def exchange(self, type_: str, seq: int, values: Sequence[float], what: str) -> tuple[float, ...]:
        """Send one frame, return the doubles of the board's answer; its round trip goes into :attr:`trips`.

        Raises
        ------
        PilError
            A timeout, a bad frame, a reset, an error code of the model or a closed connection.
        """
        start = time.perf_counter()
        self._socket.sendall(frame(ord(type_), seq, values))
        answer, echoed, out = self._receive(self.timeout, what)
        self.trips.times.append(time.perf_counter() - start)
        if answer == ord("H"):
            raise TargetResetError(f"{self.label}: {what}: the board booted again (a target reset)")
        if answer == ord("X"):
            raise BadFrameError(f"{self.label}: {what}: the board received a bad frame")
        if answer == ord("E"):
            raise PilError(f"{self.label}: {what}: the model's step returned code {int(out[0])} on the board")
        if answer != ord("Y") or echoed != seq:
            raise BadFrameError(f"{self.label}: {what}: the board answered {chr(answer)!r} #{echoed}, "
                                f"expected 'Y' #{seq}")
        return out

    def close(self) -> None:
        """Ask the image to exit; stop the emulator if it does not within a second; remove the socket folder."""
        try:
            if self._socket is not None:
                try:
                    self._socket.sendall(frame(ord("Q"), 0))
                except OSError:
                    pass
                self._socket.close()
            if self._process is not None and self._process.poll() is None:
                try:
                    self._process.wait(timeout=1.0)
                except subprocess.TimeoutExpired:
                    self._process.kill()
                    self._process.wait()
        finally:
            if hasattr(self, "_stderr"):
                self._stderr.close()
            self._tmp.cleanup()

    @property
    def process(self) -> subprocess.Popen | None:
        """The emulator's process."""
        return self._process


class BoardProxy:
    """The component's ``fmi2GetReal``, ``fmi2SetReal`` and ``fmi2DoStep`` answered by a :class:`Board`.

    Parameters
    ----------
    board : Board
    entry : PlanComponent
        The component's entry of the case's plan.
    description : ModelDescription
        Its FMU's (FMPy), for the order of its inputs and outputs.
    """

    def __init__(self, board: Board, entry, description, start_time: float, step: float, after_step=None):
        variables = description.modelVariables
        inputs = [v for v in variables if v.causality == "input"]
        outputs = [v for v in variables if v.causality == "output"]
        if (board.n_inputs, board.n_outputs) != (len(inputs), len(outputs)):
            raise BadFrameError(f"{board.label}: the board's model has {board.n_inputs} inputs and "
                                f"{board.n_outputs} outputs, its FMU {len(inputs)} and {len(outputs)}")
        self.board = board
        self.t0, self.h = start_time, step
        self.input_index = {v.valueReference: i for i, v in enumerate(inputs)}
        self.output_index = {v.valueReference: i for i, v in enumerate(outputs)}
        self.inputs = [float(v.start) if v.start not in (None, "") else 0.0 for v in inputs]
        starts = {s.vr: s.value for s in entry.starts}
        for vr, i in self.input_index.items():
            if vr in starts:
                self.inputs[i] = float(starts[vr])
        self.has_state = bool(entry.state)
        self.k = 0
        self.current: tuple[float, ...] | None = None
        """The outputs at t_k (the step of point k sent), or None."""
        self.after: tuple[float, ...] | None = None
        """The outputs after the last step (state-only outputs of the next point)."""
        self.after_step = after_step

    def _what(self) -> str:
        return f"point {self.k} (t = {self.t0 + self.k * self.h:g} s)"

    def _step(self) -> None:
        answer = self.board.exchange("T" if self.has_state else "S", self.k, self.inputs, self._what())
        n = self.board.n_outputs
        self.current = answer[:n]
        self.after = answer[n:] if self.has_state else None

    def get_real(self, instance, vrs, n, values) -> int:
        """State-only or feedthrough outputs into ``values``: which, by whether the inputs of point k came."""
        if self.current is None and self._inputs_set:
            self._step()
        if self.current is not None:
            source = self.current
        else:  # the state-only outputs at t_k, before the inputs of point k
            if self.after is None:
                self.after = self.board.exchange("O", self.k, self.inputs, self._what())
            source = self.after
        for j in range(n):
            values[j] = source[self.output_index[vrs[j]]]
        return 0

    _inputs_set = False

    def set_real(self, instance, vrs, n, values) -> int:
        """The inputs of point k (sent with its step)."""
        for j in range(n):
            self.inputs[self.input_index[vrs[j]]] = values[j]
        self._inputs_set = True
        return 0

    def do_step(self, instance, t, h, no_set_state_prior) -> int:
        """The end of point k: its step sent if no feedthrough output asked for it."""
        if self.current is None:
            self._step()
        self.current = None
        self._inputs_set = False
        if self.after_step is not None:
            self.after_step(self.k)
        self.k += 1
        return 0


class Pacer:
    """``pil --realtime``: each point starts on its absolute wall-clock deadline, epoch + k h / rtf (no drift),
    and its lateness is recorded; the epoch is the end of point 0 less one period (point 0 starts the run).

    Called at the end of point k (the board proxy's ``after_step``), it sleeps until point k + 1's deadline.
    """

    def __init__(self, step: float, rtf: float, then=None):
        self.period_ns = step / rtf * 1e9
        self.then = then
        self.epoch: int | None = None
        self.lateness_ns: list[int] = [0]

    def __call__(self, k: int) -> None:
        if self.then is not None:
            self.then(k)
        now = time.monotonic_ns()
        if self.epoch is None:
            self.epoch = now - round(self.period_ns)
        deadline = self.epoch + round((k + 1) * self.period_ns)
        if now < deadline:
            time.sleep((deadline - now) * 1e-9)
        self.lateness_ns.append(max(0, time.monotonic_ns() - deadline))


def board_parameters(entry, description) -> dict[str, Any]:
    """The component's parameter values of the case (its plan's start values of the parameters)."""
    causality = {v.valueReference: v.causality for v in description.modelVariables}
    values = {}
    for s in entry.starts:
        if causality.get(s.vr) == "parameter":
            values[s.variable] = bool(s.value) if s.type == "B" else s.value
    return values


def build_board(fmu: str, preset: str | Path, parameters: dict[str, Any], target: str, folder: Path,
                defines: tuple[str, ...] = ()) -> Path:
    """Deploy ``fmu`` with ``parameters`` for ``target`` into ``folder`` and link the PIL image; its path."""
    package = deploy(preset, target, folder / fmu, fmu=fmu, parameters=parameters)
    driver = folder / "pil_board.c"
    driver.write_text(BOARD_DRIVER.read_text(encoding="utf-8").replace("NAME", fmu), encoding="utf-8")
    return build_image([(package, fmu)], driver, folder / "pil.elf", TARGETS[target], defines=defines)


def pil_master_class():
    """:class:`~tcpa_fmi.orchestration.master.Master` whose one component is answered by a board (see module)."""
    import functools

    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.native_loop import python_segment

    class PilMaster(Master):
        proxy: BoardProxy | None = None
        component: str = ""

        def _segments(self, plan):
            bound, _ = super()._segments(plan)
            index = [e.name for e in plan.components].index(self.component)
            c = bound.components[index]
            c.get_real, c.set_real, c.do_step = self.proxy.get_real, self.proxy.set_real, self.proxy.do_step
            return bound, functools.partial(python_segment, bound)

    return PilMaster


@dataclass(frozen=True)
class PilCase:
    """One case's processor-in-the-loop run."""

    case: str
    result: np.ndarray
    round_trips: dict[str, float]
    steps_per_second: float
    """Points per second of wall time of the whole loop (host FMUs, frames, the emulated board)."""
    lateness: dict[str, float] | None = None
    """With ``realtime``: the lateness of the points' starts (:func:`~tcpa_fmi.orchestration.native_loop.
    realtime.lateness_summary`: points, p50, p99, max [s], overruns beyond one period)."""


@dataclass(frozen=True)
class PilRun:
    """What :func:`pil` produced."""

    scenario: Any
    target: str
    component: str
    cases: list[PilCase]
    out_dir: Path | None
    files: list[Path]


def pil(scenario, component: str, target: str, *, cases: Sequence[str] | None = None,
        out: str | Path | None = None, fmu_dir: str | Path | None = None, stop_time: float | None = None,
        timeout: float = 5.0, defines: tuple[str, ...] = (), after_step=None, figures: bool = True,
        set: Mapping[str, Any] | None = None, presets: Mapping[str, str | Path] | None = None,
        realtime: bool = False, rtf: float = 1.0) -> PilRun:
    """Run a scenario with ``component`` on ``target``'s emulated board and the others on the host.

    Parameters
    ----------
    scenario : str, Path or Scenario
        Scenario id or path.
    component : str
        The scenario's component to put on the board (its FMU one of :data:`DEPLOYABLE`).
    target : {"cortex-m7", "cortex-m4f"}
    cases : sequence of str, optional
        Case names (default: all).
    out : str or Path, optional
        Results root: ``out/<id>/<case>.csv``, ``metrics.json`` and the figures as ``tcpa-fmi run`` writes them,
        only once every case ran (a shortened ``stop_time``: the CSVs only, the metrics' windows need the whole
        horizon).  Default: nothing written.
    fmu_dir : str or Path, optional
        The host's native FMUs (default: the build folder, missing FMUs built first).
    stop_time : float, optional
        [s], a shorter horizon than the scenario's.
    timeout : float
        [s] for each answer of the board.
    defines : tuple of str
        Extra ``-D`` flags of the board's image (the tests' fault builds: ``-DPIL_STALL_AT=k``, ...).
    after_step : callable, optional
        Called with k after each point's step (the tests kill the emulator from it).
    set, presets : dict, optional
        ``--set`` and ``--preset`` as for :func:`tcpa_fmi.run`: the board's parameters and the host's start
        values come from the one resolver (a designed controller's preset puts that controller on the board).
    realtime : bool
        Pace the loop to the wall clock on absolute deadlines (:class:`Pacer`), the rig's rehearsal, and report
        each case's lateness.
    rtf : float
        With ``realtime``: simulated seconds per wall second (> 0).

    Raises
    ------
    PilRequestError
        An unknown component or target, a model that cannot be deployed, an event that sets the component.
    PilError
        The board failed (see the module).
    """
    from tcpa_fmi.orchestration import api
    from tcpa_fmi.orchestration.results import write_scenario_results
    from tcpa_fmi.orchestration.runner import select_cases

    from tcpa_fmi.orchestration.start_values import with_options

    overrides, chosen_presets = api._options(set, presets)
    loaded = with_options(api._scenario(scenario), chosen_presets, overrides)
    if target not in TARGETS or target == "host":
        raise PilRequestError(f"--target {target!r}: one of cortex-m7, cortex-m4f")
    if component not in loaded.components:
        raise PilRequestError(f"{loaded.path}: --component {component!r}: no such component "
                              f"(has: {', '.join(loaded.components)})")
    fmu = loaded.components[component].fmu
    if fmu not in DEPLOYABLE:
        raise PilRequestError(f"{loaded.path}: components.{component}.fmu = {fmu!r} cannot be deployed "
                              f"(one of {', '.join(DEPLOYABLE)})")
    if realtime and not (isinstance(rtf, (int, float)) and math.isfinite(rtf) and rtf > 0):
        raise PilRequestError(f"--rtf {rtf!r}: must be a positive number (simulated seconds per wall second)")
    if stop_time is not None and not loaded.start_time < stop_time <= loaded.stop_time:
        raise PilRequestError(f"--stop-time {stop_time!r}: must lie in ({loaded.start_time:g}, "
                              f"{loaded.stop_time:g}] s")
    folder = api._ensure_built(loaded, "native", None if fmu_dir is None else Path(fmu_dir))
    chosen = select_cases(loaded, cases)
    PilMaster = pil_master_class()
    done: list[PilCase] = []
    images: dict[tuple, Path] = {}
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_pil_build_") as build, \
            PilMaster(loaded, folder, loop="python") as master:
        master.component = component
        description = master._instances[component].description
        for case in chosen:
            plan = master.plan(case)
            index = [e.name for e in plan.components].index(component)
            entry = plan.components[index]
            events = [e for e in plan.events if e.component == index]
            if events:
                raise PilRequestError(f"{loaded.path}: case {case.name} sets {component}.{events[0].setting.variable} "
                                      f"at t = {loaded.start_time + events[0].k * loaded.step_size:g} s: a board's "
                                      "parameters are baked in, events on it are not supported")
            parameters = board_parameters(entry, description)
            key = tuple(sorted((k, repr(v)) for k, v in parameters.items()))
            if key not in images:
                preset = master.scenario.components[component].preset or load_interface(fmu_sources_dir() / fmu).preset[0]
                images[key] = build_board(fmu, preset, parameters, target,
                                          Path(build) / f"image{len(images)}", defines)
            label = f"{loaded.id} case {case.name} on {target}"
            board = Board(images[key], target, timeout, label).start()
            try:
                pacer = Pacer(loaded.step_size, rtf, after_step) if realtime else None
                master.proxy = BoardProxy(board, entry, description, loaded.start_time, loaded.step_size,
                                          pacer if realtime else after_step)
                begin = time.perf_counter()
                result = master.run_case(case, stop_time)
                wall = time.perf_counter() - begin
            finally:
                board.close()
            lateness = None
            if pacer is not None:
                from tcpa_fmi.orchestration.native_loop.realtime import lateness_summary

                lateness = lateness_summary(np.asarray(pacer.lateness_ns[:len(result)]), pacer.period_ns)
            done.append(PilCase(case.name, result, board.trips.summary(), (len(result) - 1) / wall, lateness))
            logger.info("%s: %d points, round trip median %.1f us", label, len(result) - 1,
                        1e6 * done[-1].round_trips["median"])
    files: list[Path] = []
    target_dir = None
    if out is not None:
        target_dir, files = write_scenario_results(
            loaded, chosen, {c.case: c.result for c in done}, Path(out),
            whole_horizon=stop_time is None or stop_time == loaded.stop_time, figures=figures)
    return PilRun(loaded, target, component, done, target_dir, files)
