"""Cross-compiling deployed packages for a Cortex-M with the project's zig, and inspecting the images.

An image is the packages' C files, ``freestanding/libc.c`` once, ``startup.c`` (vector table, the FPU enabled
before any FPU instruction, semihosting) and a driver, linked with ``mps2.ld`` for QEMU's MPS2 boards, unused
sections dropped (``--gc-sections``).  Every build uses ``-ffp-contract=off`` (no fused multiply-add: the same
roundings as the host build).  zig links its compiler_rt (the soft-float helpers, ``sqrt``, ``sin``, ``fmod``,
``floor``, ``memcpy``, ``memset``); there is no C library.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.fmu.native_build import zig_cc

HERE = Path(__file__).resolve().parent
STARTUP = HERE / "startup.c"
LINKER_SCRIPT = HERE / "mps2.ld"

CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-ffunction-sections", "-fdata-sections", "-g0",
          "-Wall", "-Wno-unused-function", "-Wno-unused-variable", "-Wno-unused-but-set-variable")
"""Flags of every bare-metal compile."""


@dataclass(frozen=True)
class Target:
    """A deployment target: zig's target and CPU, the QEMU board that emulates it."""

    name: str
    zig_target: str
    cpu_flags: tuple[str, ...]
    machine: str
    description: str
    double_fpu: bool


TARGETS: dict[str, Target] = {
    "host": Target("host", "", (), "", "the machine's own C compiler and C library", True),
    "cortex-m4f": Target("cortex-m4f", "thumb-freestanding-eabihf", ("-mcpu=cortex_m4+vfp4d16sp",), "mps2-an386",
                         "Cortex-M4F, single-precision FPU (doubles in software)", False),
    "cortex-m7": Target("cortex-m7", "thumb-freestanding-eabihf", ("-mcpu=cortex_m7+fp_armv8d16",), "mps2-an500",
                        "Cortex-M7, double-precision FPU", True),
}
"""The targets of ``tcpa-fmi deploy --target``."""


class ImageBuildError(TcpaFmiError, RuntimeError):
    """zig failed to compile or link an image (its output in the message)."""

    exit_code = EXIT_FAILED


def _compile(target: Target, args: list[str], what: str) -> None:
    done = zig_cc(target.zig_target, [*target.cpu_flags, *CFLAGS, *args])
    if done.returncode != 0:
        from tcpa_fmi.orchestration.deploy.package import DeployBuildError

        raise DeployBuildError(f"zig cc -target {target.zig_target} {' '.join(target.cpu_flags)} failed for "
                               f"{what}:\n{done.stderr.strip()}")


def build_image(packages: list[tuple[Path, str]], driver: Path, out: Path, target: Target,
                defines: tuple[str, ...] = ()) -> Path:
    """Link ``packages`` (folder, model name) and ``driver`` into the ELF image ``out`` for ``target``.

    Each package is compiled with ``-DFMI2_FUNCTION_PREFIX=<Name>_`` (its core's names apart from the others'),
    the first package's ``freestanding/libc.c`` once.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_image_") as tmp:
        objects = []
        for folder, name in packages:
            folder = folder.resolve()
            for source in sorted(folder.glob("*.c")):
                obj = Path(tmp) / f"{name}_{source.stem}.o"
                _compile(target, [f"-DFMI2_FUNCTION_PREFIX={name}_", "-I", str(folder / "freestanding"),
                                  "-I", str(folder), "-c", str(source), "-o", str(obj)], f"{name}/{source.name}")
                objects.append(obj)
        first = packages[0][0].resolve() if packages else None
        extra = [driver.resolve(), STARTUP]
        if first is not None:
            extra.insert(0, first / "freestanding" / "libc.c")
        includes = ["-I", str(HERE)] + [a for folder, _ in packages for a in ("-I", str(folder.resolve()))]
        if first is not None:
            includes += ["-I", str(first / "freestanding")]
        for source in extra:
            obj = Path(tmp) / f"_{source.stem}.o"
            _compile(target, [*defines, *includes, "-c", str(source), "-o", str(obj)], source.name)
            objects.append(obj)
        _compile(target, ["-T", str(LINKER_SCRIPT), "-Wl,--gc-sections", "-o", str(out.resolve()),
                          *map(str, objects)], f"the image {out.name}")
    return out


def sizes(image: Path) -> dict[str, int]:
    """``text``, ``data`` and ``bss`` of an ELF image (Berkeley ``size``: text includes read-only data)."""
    tool = shutil.which("llvm-size") or shutil.which("size")
    if tool is None:
        raise FileNotFoundError("no size tool (llvm-size, size) found")
    lines = subprocess.run([tool, str(image)], capture_output=True, text=True, check=True).stdout.splitlines()
    text, data, bss = (int(x) for x in lines[1].split()[:3])
    return {"text": text, "data": data, "bss": bss}


def symbols(image: Path) -> set[str]:
    """The names of an ELF image's defined symbols (``nm``)."""
    tool = shutil.which("llvm-nm") or shutil.which("nm")
    if tool is None:
        raise FileNotFoundError("no nm found")
    listing = subprocess.run([tool, str(image)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in listing.splitlines() if line.strip()}


SOFT_DOUBLE = re.compile(r"^__aeabi_d|^__aeabi_[ui]2d$|^__aeabi_[ul]*2d$|^__(add|sub|mul|div)df3$")
"""The soft-float double helpers of compiler_rt."""
FORBIDDEN = ("malloc", "calloc", "realloc", "free", "printf", "snprintf", "vsnprintf", "sprintf", "puts")


def probe_driver(name: str) -> str:
    """A driver that initialises the model, steps it 1000 times on zero inputs and resets it (for the sizes)."""
    return f"""#include "tcpa_{name}.h"
#include "semihost.h"
static tcpa_{name} model;
int main(void) {{
    double in[TCPA_{name}_N_INPUTS + 1] = {{0}}, out[TCPA_{name}_N_OUTPUTS + 1];
    int k, code = tcpa_{name}_init(&model);
    for (k = 0; code == 0 && k < 1000; k++) code = tcpa_{name}_step(&model, in, out);
    tcpa_{name}_reset(&model);
    return code;
}}
"""


EMPTY_DRIVER = '#include "semihost.h"\nint main(void) { return 0; }\n'


def inspect_package(folder: Path, name: str, target: Target) -> str:
    """Cross-compile the package in ``folder`` for ``target``; its resource figures as Markdown.

    The sizes are those of an image with the model (init, step, reset called) less those of the same image
    without it (start-up and semihosting only).
    """
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_inspect_") as tmp:
        tmp = Path(tmp)
        (tmp / "probe.c").write_text(probe_driver(name), encoding="utf-8")
        (tmp / "empty.c").write_text(EMPTY_DRIVER, encoding="utf-8")
        image = build_image([(folder, name)], tmp / "probe.c", tmp / "probe.elf", target)
        base = build_image([], tmp / "empty.c", tmp / "empty.elf", target)
        with_model, without = sizes(image), sizes(base)
        names = symbols(image)
    share = {k: with_model[k] - without[k] for k in with_model}
    soft = sorted(s for s in names if SOFT_DOUBLE.search(s))
    bad = sorted(s for s in names if s in FORBIDDEN)
    if bad:
        from tcpa_fmi.orchestration.deploy.package import DeployBuildError

        raise DeployBuildError(f"the {target.name} image of {name} holds {', '.join(bad)}: not freestanding")
    lines = [f"Cross-compiled for {target.name} ({target.description}) with zig: "
             f"`-target {target.zig_target} {' '.join(target.cpu_flags)} {' '.join(CFLAGS)}`, linked with "
             "`--gc-sections`.", "",
             "| section | bytes |", "|---|---|",
             *[f"| {k} | {v} |" for k, v in share.items()], "",
             "(the image that initialises, steps and resets the model, less the same image without it). "
             "No allocator, no printf; "
             + ("no soft-float double helper." if not soft else
                f"the soft-float double helpers of compiler_rt: {', '.join(soft)}"
                + (" (the M4F's FPU is single precision: its doubles are computed in software, IEEE exact)."
                   if not target.double_fpu else "."))]
    return "\n".join(lines)
