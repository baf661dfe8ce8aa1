"""Cost of one controller step on an emulated Cortex-M: instructions counted by QEMU, and the stack painted.

Method.  ``qemu-system-arm -icount shift=0`` advances the board's virtual clock by exactly 1 ns per executed
instruction.  The MPS2 boards clock SysTick (``CLKSOURCE`` = the processor clock) at 25 MHz, so it counts down one
tick per 40 instructions; QEMU's MPS2 models have no DWT cycle counter (``DWT_CYCCNT`` reads 0).  The image first
calibrates the tick against a block of 40000 ``nop`` instructions (:data:`CALIBRATION_NOPS`), then steps the
deployed controller on its FMU's recorded input trace (``fmus/<Name>/<Name>_in.csv`` held over ``Ts``), reading
SysTick once per step: the consecutive differences telescope, so the mean per step is exact to one tick over the
whole run, the largest and smallest single step to one tick (40 instructions).  The same loop over an empty step
function (two instructions) is subtracted: what remains is the step function's own instructions, call included.

The stack: before init, and again before the steps, the image paints the 16 KiB below its frame with a pattern;
after each, the deepest word overwritten gives the stack that init, and the steps and reset, used (below the
driver's ``main``: the measuring loop's own frame, a few words, included).

QEMU is not cycle-accurate: an instruction count is not a cycle count.  The headroom (:func:`headroom`) converts it
at one cycle per instruction, an estimate: a Cortex-M4 takes 1 to 14 cycles per instruction (divisions, loads
from flash with wait states, branches), a Cortex-M7 may dual-issue (fewer cycles than instructions) or stall on
its caches.
"""

from __future__ import annotations

import csv
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tcpa_fmi.fmu.build import load_interface
from tcpa_fmi.locations import fmu_sources_dir
from tcpa_fmi.orchestration.deploy.package import CONTROLLERS, c_double, deploy, sample_period_of, starts_of
from tcpa_fmi.orchestration.deploy.qemu import EmulatorError, run_image
from tcpa_fmi.orchestration.deploy.target import TARGETS, build_image

CALIBRATION_NOPS = 40000
"""``nop`` instructions of the calibration block."""
STACK_PAINT_BYTES = 16384
"""Bytes of stack painted below the driver's frame."""
CLOCK_HZ = {"cortex-m4f": 100e6, "cortex-m7": 216e6}
"""The clock of the headroom estimate [Hz]: a 100 MHz Cortex-M4F, a 216 MHz Cortex-M7."""
PERIOD = 0.001
"""The control period of the headroom estimate [s]."""

COST_DRIVER = r"""/* Instructions per step of the deployed NAME under QEMU -icount shift=0 (see cost.py). */
#include <stdint.h>

#include "semihost.h"
#include "tcpa_NAME.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define ELAPSED(a, b) (((a) - (b)) & 0xFFFFFFu) /* SysTick counts down, 24 bits */
#define PAINT 0x5AA5C33Cu
#define PAINT_WORDS (PAINT_BYTES / 4)

static const double TRACE[N_STEPS][TCPA_NAME_N_INPUTS] = {
TRACE_ROWS
};
static tcpa_NAME model;
static double out[TCPA_NAME_N_OUTPUTS];
typedef int (*step_fn)(tcpa_NAME *, const double *, double *);

__attribute__((noinline)) static int empty_step(tcpa_NAME *c, const double *in, double *o) {
    (void)c; (void)in; (void)o;
    return 0;
}

/* The ticks of each step: their sum (telescoped), largest and smallest. */
__attribute__((noinline)) static int run(step_fn step, uint64_t *total, uint32_t *most, uint32_t *least) {
    uint32_t previous, now, d;
    long k;
    int code = 0;
    *total = 0;
    *most = 0;
    *least = 0xFFFFFFu;
    previous = SYST_CVR;
    for (k = 0; k < N_STEPS; k++) {
        code |= step(&model, TRACE[k], out);
        now = SYST_CVR;
        d = ELAPSED(previous, now);
        *total += d;
        if (d > *most) *most = d;
        if (d < *least) *least = d;
        previous = now;
    }
    return code;
}

/* Paint from PAINT_WORDS below mark up to just below this function's own frame. */
__attribute__((noinline)) static void paint(volatile uint32_t *mark) {
    volatile uint32_t here = 0;
    volatile uint32_t *p = mark - PAINT_WORDS;
    while (p < &here - 16) *p++ = PAINT;
}

/* The bytes between mark and the deepest word no longer painted. */
__attribute__((noinline)) static uint32_t unpainted(volatile uint32_t *mark) {
    volatile uint32_t *p = mark - PAINT_WORDS;
    while (p < mark && *p == PAINT) p++;
    return (uint32_t)((mark - p) * 4);
}

static void put(const char *key, uint64_t value) {
    semihost_puts(key);
    semihost_puts(" ");
    semihost_hex64(value);
    semihost_puts("\n");
}

int main(void) {
    uint64_t total;
    uint32_t most, least, a, b;
    volatile uint32_t mark = 0;
    int code;
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5; /* enabled, the processor clock, no interrupt */
    while (SYST_CVR == 0) {
    }
    a = SYST_CVR;
    __asm__ volatile(".rept CALIBRATION_NOPS\n nop\n .endr\n");
    b = SYST_CVR;
    put("calibration", ELAPSED(a, b));
    code = tcpa_NAME_init(&model);
    if (code) return 10 + code;
    run(empty_step, &total, &most, &least);
    put("empty_total", total);
    put("empty_max", most);
    put("empty_min", least);
    paint(&mark);
    code = tcpa_NAME_init(&model);
    if (code) return 10 + code;
    put("stack_init", unpainted(&mark));
    paint(&mark);
    if ((code = run(tcpa_NAME_step, &total, &most, &least)) != 0) return 20 + code;
    tcpa_NAME_reset(&model);
    put("stack", unpainted(&mark));
    put("steps", N_STEPS);
    put("step_total", total);
    put("step_max", most);
    put("step_min", least);
    return 0;
}
"""


@dataclass(frozen=True)
class StepCost:
    """The measured cost of one controller step on one board.

    Attributes
    ----------
    name, target : str
        The controller and the target (:data:`~tcpa_fmi.orchestration.deploy.target.TARGETS`).
    steps : int
        Steps measured (the recorded input trace).
    mean, worst, best : float
        Instructions per step: the mean (exact to 40 / ``steps``), the largest and smallest (to 40).
    resolution : int
        Instructions per SysTick tick (the calibration: 40).
    stack : int
        Bytes of stack below the driver's frame that the steps and reset used (the driver's loop frame included).
    stack_init : int
        Bytes of stack below the driver's frame that init used (the parameter checks, the exact ZOH).
    """

    name: str
    target: str
    steps: int
    mean: float
    worst: float
    best: float
    resolution: int
    stack: int
    stack_init: int

    def headroom(self) -> float:
        """The share of a :data:`PERIOD` at :data:`CLOCK_HZ` one worst step leaves free, at 1 cycle/instruction."""
        return headroom(self.worst, self.target)


def headroom(instructions: float, target: str) -> float:
    """``1 - instructions / (clock * period)``: the free share of one period, one cycle per instruction (an estimate)."""
    return 1.0 - instructions / (CLOCK_HZ[target] * PERIOD)


def input_trace(name: str, ts: float) -> list[list[float]]:
    """``name``'s recorded input trace held over steps of ``ts`` [s], to 1 s after its last row: rows of inputs."""
    interface = load_interface(fmu_sources_dir() / name)
    inputs = [v.name for v in interface.variables if v.causality == "input"]
    with open(fmu_sources_dir() / name / f"{name}_in.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    times = [float(r["time"]) for r in rows]
    n = int(round((times[-1] + 1.0) / ts))
    trace, i = [], 0
    for k in range(n):
        while i + 1 < len(rows) and times[i + 1] <= k * ts + 1e-12:
            i += 1
        trace.append([float(rows[i][v]) for v in inputs])
    return trace


def cost_driver(name: str, trace: list[list[float]]) -> str:
    """The C text of the measuring image's driver for ``name`` over ``trace``."""
    rows = ",\n".join("    {" + ", ".join(c_double(x).split(" /*")[0] for x in row) + "}" for row in trace)
    return (COST_DRIVER.replace("TRACE_ROWS", rows).replace("NAME", name)
            .replace("N_STEPS", str(len(trace))).replace("PAINT_BYTES", str(STACK_PAINT_BYTES))
            .replace("CALIBRATION_NOPS", str(CALIBRATION_NOPS)))


def parse_cost(text: str) -> dict[str, int]:
    """The ``key value`` lines the measuring image printed (values in hex)."""
    values = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2:
            values[parts[0]] = int(parts[1], 16)
    return values


def measure(name: str, target: str, preset: str | None = None, timeout: float = 600.0) -> StepCost:
    """Deploy ``name`` for ``target`` (its thesis preset unless ``preset``) and count its instructions per step.

    Raises
    ------
    EmulatorError
        If QEMU is missing or fails, or the calibration is not a whole number of instructions per tick.
    """
    interface = load_interface(fmu_sources_dir() / name)
    preset = preset or interface.preset[0]
    _, starts = starts_of(name, preset, None)
    trace = input_trace(name, sample_period_of(interface, starts))
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_cost_") as tmp:
        tmp = Path(tmp)
        package = deploy(preset, target, tmp / name, fmu=name)
        driver = tmp / "cost.c"
        driver.write_text(cost_driver(name, trace), encoding="utf-8")
        image = build_image([(package, name)], driver, tmp / "cost.elf", TARGETS[target])
        values = parse_cost(run_image(image, TARGETS[target], timeout, icount=True))
    ticks = values.get("calibration", 0)
    if ticks == 0 or abs(CALIBRATION_NOPS / ticks - round(CALIBRATION_NOPS / ticks)) > 0.01 * CALIBRATION_NOPS / ticks:
        raise EmulatorError(f"{name} on {TARGETS[target].machine}: {CALIBRATION_NOPS} nops took {ticks} SysTick "
                            "ticks, not a whole number of instructions per tick (is -icount shift=0 in effect?)")
    per_tick = round(CALIBRATION_NOPS / ticks)
    n = values["steps"]
    empty = values["empty_total"] / n
    return StepCost(name, target, n, mean=per_tick * (values["step_total"] / n - empty),
                    worst=per_tick * (values["step_max"] - values["empty_min"]),
                    best=per_tick * max(values["step_min"] - values["empty_max"], 0),
                    resolution=per_tick, stack=values["stack"], stack_init=values["stack_init"])


def cost_table(costs: list[StepCost]) -> str:
    """The costs as a Markdown table, one row per controller, the targets side by side."""
    order = ("cortex-m7", "cortex-m4f")
    targets = sorted({c.target for c in costs}, key=order.index)
    by = {(c.name, c.target): c for c in costs}
    names = [n for n in CONTROLLERS if any((n, t) in by for t in targets)]
    head = ["controller", "steps"]
    for t in targets:
        head += [f"{t} mean [instr]", f"{t} max [instr]", f"{t} stack step / init [B]",
                 f"{t} headroom @ {CLOCK_HZ[t] / 1e6:g} MHz, 1 ms"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for n in names:
        row = [n, str(next(by[n, t].steps for t in targets if (n, t) in by))]
        for t in targets:
            c = by.get((n, t))
            row += (["-"] * 4 if c is None else
                    [f"{c.mean:.0f}", f"{c.worst:.0f}", f"{c.stack} / {c.stack_init}",
                     f"{100 * c.headroom():.1f} %"])
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
