"""Running deployed images on QEMU's emulated Cortex-M boards, and the on-target closed loop of ``ch3_2_step``.

``qemu-system-arm -M <board> -semihosting-config enable=on,target=native -kernel image``: the image writes through
semihosting (SYS_WRITE0) and exits with its code through SYS_EXIT_EXTENDED (``startup.c``).  QEMU is not
cycle-accurate: its figures are instructions, not time.
"""

from __future__ import annotations

import shutil
import struct
import subprocess
import tempfile
from pathlib import Path

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.orchestration.deploy.package import deploy
from tcpa_fmi.orchestration.deploy.target import TARGETS, Target, build_image

QEMU = "qemu-system-arm"


class EmulatorError(TcpaFmiError, RuntimeError):
    """QEMU is missing, timed out, or the image failed (its exit code and output in the message)."""

    exit_code = EXIT_FAILED


def qemu_command(image: Path, target: Target, output: Path, icount: bool = False) -> list[str]:
    """The command that runs ``image`` on ``target``'s board, its semihosting output into the file ``output``."""
    exe = shutil.which(QEMU)
    if exe is None:
        raise EmulatorError(f"{QEMU} not found (Debian: apt-get install qemu-system-arm)")
    return [exe, "-M", target.machine, "-display", "none", "-monitor", "none", "-serial", "null",
            "-chardev", f"file,id=semihosting,path={output}",
            "-semihosting-config", "enable=on,target=native,chardev=semihosting",
            *(["-icount", "shift=0"] if icount else []), "-kernel", str(image)]


def run_image(image: Path, target: Target, timeout: float = 300.0, icount: bool = False) -> str:
    """Run ``image`` on ``target``'s board; its semihosting output.

    Raises
    ------
    EmulatorError
        If QEMU is missing, the run exceeds ``timeout`` [s], or the image exits with a nonzero code.
    """
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_qemu_") as tmp:
        output = Path(tmp) / "semihosting.txt"
        command = qemu_command(image, target, output, icount)
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=timeout,
                                  stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            raise EmulatorError(f"{image.name} on {target.machine}: no exit within {timeout:g} s") from None
        text = output.read_text(encoding="utf-8", errors="replace") if output.exists() else ""
    if done.returncode != 0:
        raise EmulatorError(f"{image.name} on {target.machine} exited with {done.returncode}:\n"
                            f"{text[-2000:]}{done.stderr[-2000:]}")
    return text


LOOP_PARAMETERS = {"Reference": {"kind": "step", "start_time": 1.0, "offset": 0.0, "amplitude": 6.0},
                   "PiController": {"anti_windup": True}, "TcpaPlant": {}}
"""``ch3_2_step``'s case ``controller=PI-AW, amplitude=6`` over the ``ch3_2`` preset."""
LOOP_CASE = "controller-PI-AW_amplitude-6"
LOOP_STEPS = 20000
"""20 s at 1 ms."""

LOOP_DRIVER = r"""/* ch3_2_step PI-AW 6 % on the target: Reference, PiController, TcpaPlant, each a deployed package, called in
 * orchestration/core/cosim.c's order at every point k (the state outputs, then each component's inputs set and
 * its outputs read, then every component stepped), 20 s at 1 ms.  Prints "<k> <plant.y> <controller.u>" per
 * point, the doubles as 16 hex digits of their bits. */
#include <stdint.h>

#include "semihost.h"
#include "tcpa_PiController.h"
#include "tcpa_Reference.h"
#include "tcpa_TcpaPlant.h"

static tcpa_Reference reference;
static tcpa_PiController controller;
static tcpa_TcpaPlant plant;

static uint64_t bits(double x) {
    union { double d; uint64_t u; } v;
    v.d = x;
    return v.u;
}

static void put_index(long k) {
    char text[12];
    int n = 0, i;
    do {
        text[n++] = (char)('0' + k % 10);
        k /= 10;
    } while (k);
    for (i = n - 1; i >= 0; i--) {
        char c[2] = {text[i], 0};
        semihost_puts(c);
    }
}

int main(void) {
    double r_out[TCPA_Reference_N_OUTPUTS], c_in[TCPA_PiController_N_INPUTS], c_out[TCPA_PiController_N_OUTPUTS];
    double p_in[TCPA_TcpaPlant_N_INPUTS] = {0}, p_out[TCPA_TcpaPlant_N_OUTPUTS];
    long k;
    int code;
    if ((code = tcpa_Reference_init(&reference)) != 0) return 10 + code;
    if ((code = tcpa_PiController_init(&controller)) != 0) return 20 + code;
    if ((code = tcpa_TcpaPlant_init(&plant)) != 0) return 30 + code;
    for (k = 0; k <= STEPS; k++) {
        const int last = k == STEPS; /* the last point: outputs only, no step after it */
        /* the state outputs: r, and the plant's y (its state only: the held v does not change it) */
        if ((code = (last ? tcpa_Reference_outputs : tcpa_Reference_step)(&reference, 0, r_out)) != 0) return 40 + code;
        if ((code = tcpa_TcpaPlant_outputs(&plant, p_in, p_out)) != 0) return 50 + code;
        c_in[TCPA_PiController_IN_r] = r_out[TCPA_Reference_OUT_r];
        c_in[TCPA_PiController_IN_y] = p_out[TCPA_TcpaPlant_OUT_y];
        if ((code = (last ? tcpa_PiController_outputs : tcpa_PiController_step)(&controller, c_in, c_out)) != 0)
            return 60 + code;
        p_in[TCPA_TcpaPlant_IN_v] = c_out[TCPA_PiController_OUT_v];
        if ((code = (last ? tcpa_TcpaPlant_outputs : tcpa_TcpaPlant_step)(&plant, p_in, p_out)) != 0) return 70 + code;
        put_index(k);
        semihost_puts(" ");
        semihost_hex64(bits(c_in[TCPA_PiController_IN_y]));
        semihost_puts(" ");
        semihost_hex64(bits(c_out[TCPA_PiController_OUT_u]));
        semihost_puts("\n");
    }
    return 0;
}
"""


def build_loop(target: str, folder: Path, preset: str = "ch3_2", steps: int = LOOP_STEPS) -> Path:
    """Deploy the three models of the loop into ``folder`` for ``target`` and link the loop image; its path."""
    t = TARGETS[target]
    packages = []
    for name, parameters in LOOP_PARAMETERS.items():
        packages.append((deploy(preset, target, folder / name, fmu=name, parameters=parameters), name))
    driver = folder / "loop.c"
    driver.write_text(LOOP_DRIVER, encoding="utf-8")
    return build_image(packages, driver, folder / "loop.elf", t, defines=(f"-DSTEPS={steps}",))


def parse_loop_output(text: str) -> list[tuple[int, float, float]]:
    """The points the loop image printed: (k, plant.y, controller.u)."""
    rows = []
    for line in text.splitlines():
        parts = line.split()
        if len(parts) != 3 or not parts[0].isdigit():
            continue
        y, u = (struct.unpack("<d", int(p, 16).to_bytes(8, "little"))[0] for p in parts[1:])
        rows.append((int(parts[0]), y, u))
    return rows


def run_loop(target: str, preset: str = "ch3_2", timeout: float = 600.0) -> list[tuple[int, float, float]]:
    """The on-target closed loop of ``ch3_2_step`` PI-AW 6 % on ``target``'s emulated board: (k, y, u) per point."""
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_loop_") as tmp:
        image = build_loop(target, Path(tmp), preset)
        return parse_loop_output(run_image(image, TARGETS[target], timeout))
