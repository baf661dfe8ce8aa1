"""Compile the loop FMU's C with zig cc: ``loop.c`` as the model of ``fmus/runtime``, cached.

The loop FMU is one more model on the runtime's hooks (``fmus/runtime/runtime.h``):
its sources are the runtime of its FMI version, the co-simulation core
(``orchestration/core/cosim.c``), ``loop.c``, the plan as C data
(``loop_plan.c``, :mod:`~.plan_source`) and the variable table generated
for the plan's outputs and inputs by the generator of the native FMUs
(:func:`tcpa_fmi.fmu.fmi2.interface_header` / ``interface_source``), with
``MODEL_CS_ONLY`` and ``MODEL_HAS_INSTANCE_HOOKS``; the same generator writes
its model descriptions (:func:`tcpa_fmi.fmu.fmi2.model_description`,
:func:`tcpa_fmi.fmu.fmi3.model_description`).  :func:`stage_sources`
writes them into a folder (the FMU's ``sources/``); :func:`loop_libraries`
compiles them with the native FMUs' toolchain and flags (``zig cc`` from the ``ziglang``
PyPI package, :mod:`tcpa_fmi.fmu.native_build`) for the platforms of that FMI
version, into the first writable of

1. ``orchestration/export_fmu/_build/`` next to this module, in a source
   checkout only, and
2. ``export_fmu`` in the user cache folder (:func:`tcpa_fmi.locations.user_cache`,
   e.g. ``~/.cache/tcpa-fmi/export_fmu``); an installed package never writes next to itself,

as ``loop<version>-<target>-<hash><suffix>``, the hash covering the staged
sources (the plan, the variable table and instantiation token included) and the flags,
so exporting the same case again reuses the libraries.  The compiler writes
into a temporary folder and the library is renamed into place, so exports
running at the same time never read a half-written library.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from tcpa_fmi.orchestration.export_fmu.plan_source import PLAN_HEADER, PLAN_SOURCE
from tcpa_fmi.orchestration.native_loop.build import writable
from tcpa_fmi.orchestration.plan import LoopPlan
from tcpa_fmi.fmu import fmi2
from tcpa_fmi.locations import loop_cache_dirs
from tcpa_fmi.fmu.native_build import (CFLAGS, FMI_HEADERS, PLATFORMS_OF, RUNTIME_DIR, RUNTIME_HEADERS,
                                       RUNTIME_SOURCES, CompilerError, Platform, fmi2_headers_dir, platform_flags,
                                       zig_cc)
from tcpa_fmi.fmu.variables import Variable

logger = logging.getLogger(__name__)

HERE = Path(__file__).resolve().parent
CORE_DIR = HERE.parent / "core"
LOOP_SOURCES = ("loop.c",)
LOOP_HEADERS = (PLAN_HEADER,)
CORE_SOURCES = ("cosim.c",)
CORE_HEADERS = ("cosim.h",)
SWITCHES = ("MODEL_CS_ONLY", "MODEL_HAS_INSTANCE_HOOKS")
"""The runtime's optional switches the loop FMU turns on (defined in its model_interface.h)."""


@dataclass(frozen=True)
class LoopInterface(fmi2.NativeInterface):
    """The loop FMU's variable table: its GUID is the instantiation token of its plan; the descriptions of its
    variables are those of the component variables, which carry their units already."""

    token: str = ""

    @property
    def guid(self) -> str:
        return self.token

    def description_of(self, var: Variable) -> str:
        return var.description


def _description(plan: LoopPlan) -> str:
    text = f"tcpa-fmi scenario {plan.scenario}, case {plan.case}: {len(plan.components)} component FMUs " \
           f"({', '.join(c.name for c in plan.components)}) co-simulated Gauss-Seidel at {plan.step_size!r} s"
    return text + (f"; left out: {', '.join(plan.dropped)}" if plan.dropped else "")


def interface(plan: LoopPlan, identifier: str, token: str) -> LoopInterface:
    """The loop FMU's outputs (value reference i, continuous Reals named ``component.variable``) and inputs (after
    them) as a variable table: co-simulation only, no FMU state, each step a whole multiple of the scenario's
    communication step (``DefaultExperiment/stepSize``)."""
    variables = [Variable(o.name, "output", "Real", o.unit or "", o.description, 0.0, depends_on=o.depends_on)
                 for o in plan.outputs]
    variables += [Variable(i.name, "input", "Real", i.unit or "", i.description, float(i.start or 0.0))
                  for i in plan.inputs]
    return LoopInterface(name=identifier, description=_description(plan), variables=tuple(variables), starts={},
                         stop_time=plan.stop_time, step_size=plan.step_size, start_time=plan.start_time,
                         model_name=f"{plan.scenario}_{plan.case}", tool="export-fmu", switches=SWITCHES,
                         fixed_step=True, token=token)


def source_files(fmi_version: int) -> list[str]:
    """The C files of the loop FMU of ``fmi_version``, compiled together (headers beside them)."""
    return ["model_interface.c", PLAN_SOURCE, *LOOP_SOURCES, *CORE_SOURCES, *RUNTIME_SOURCES[fmi_version]]


def stage_sources(table: LoopInterface, plan: str, fmi_version: int, dest: Path) -> list[Path]:
    """Write every file of the loop FMU's ``sources/`` into ``dest``, ``plan`` as ``loop_plan.c``; the paths, sorted.

    loop.c reaches the components through the function types of both versions, so both sets of
    FMI headers are there whatever the loop's own version.
    """
    dest.mkdir(parents=True, exist_ok=True)
    copies = [HERE / name for name in LOOP_SOURCES + LOOP_HEADERS]
    copies += [CORE_DIR / name for name in CORE_SOURCES + CORE_HEADERS]
    copies += [RUNTIME_DIR / name for name in RUNTIME_SOURCES[fmi_version] + RUNTIME_HEADERS]
    copies += [fmi2_headers_dir() / name for version in (2, 3) for name in FMI_HEADERS[version]]
    for path in copies:
        shutil.copy2(path, dest / path.name)
    (dest / "model_interface.h").write_text(fmi2.interface_header(table), encoding="utf-8")
    (dest / "model_interface.c").write_text(fmi2.interface_source(table), encoding="utf-8")
    (dest / PLAN_SOURCE).write_text(plan, encoding="utf-8")
    return sorted(dest.iterdir())


def cache_dirs() -> list[Path]:
    """Candidate cache folders, first choice first."""
    return loop_cache_dirs("export_fmu", HERE / "_build")


def compiler_flags(identifier: str, platform: Platform) -> list[str]:
    """The native FMUs' flags for ``platform`` (:data:`~tcpa_fmi.fmu.native_build.CFLAGS` and
    :func:`~tcpa_fmi.fmu.native_build.platform_flags`), plus ``-ldl`` on Linux (the loop loads FMUs).

    The same flags as the native FMUs also let zig reuse the C runtime it built for them (the
    mingw-w64 one of Windows takes minutes): other flags, such as debug information, make it build another.
    """
    return [*CFLAGS, *platform_flags(identifier, platform), *(["-ldl"] if "linux" in platform.target else [])]


def library_name(sources: Sequence[Path], fmi_version: int, platform: Platform, identifier: str) -> str:
    """``loop<version>-<target>-<hash of the staged sources and the flags><suffix>``."""
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    digest.update(" ".join(compiler_flags(identifier, platform)).encode())
    return f"loop{fmi_version}-{platform.target}-{digest.hexdigest()[:16]}{platform.suffix}"


def _compile(sources: Path, fmi_version: int, platform: Platform, folder: Path, name: str, identifier: str) -> Path:
    """Compile in a private temporary folder (zig writes import libraries and debug files beside its
    output on Windows), then move the library into ``folder`` under ``name``."""
    with tempfile.TemporaryDirectory(prefix=f".{name}.", dir=folder) as tmp:
        target = Path(tmp) / f"loop{platform.suffix}"
        sources = Path(sources).resolve()
        result = zig_cc(platform.target, [*compiler_flags(identifier, platform), "-I", str(sources),
                                          "-o", str(target.resolve()),
                                          *[str(sources / f) for f in source_files(fmi_version)]])
        if result.returncode != 0:
            raise CompilerError(f"zig cc -target {platform.target} failed for the FMI {fmi_version}.0 loop FMU:\n"
                                f"{result.stderr.strip()}")
        os.replace(target, folder / name)
    logger.info("built the loop library %s", folder / name)
    return folder / name


def loop_libraries(sources: Path, fmi_version: int, identifier: str,
                   platforms: Sequence[Platform] | None = None) -> dict[Platform, Path]:
    """The compiled loop library of the staged ``sources`` per platform (default: every platform of the
    native FMUs of the version), for the binaries ``<identifier><suffix>`` of the loop FMU (the Mach-O
    install name ``@rpath/<identifier>.dylib``).

    Raises
    ------
    CompilerError
        If zig cc fails.
    OSError
        If no cache folder is writable and a library is missing.
    """
    platforms = tuple(PLATFORMS_OF[fmi_version] if platforms is None else platforms)
    files = sorted(sources.iterdir())
    found: dict[Platform, Path] = {}
    missing = []
    for platform in platforms:
        name = library_name(files, fmi_version, platform, identifier)
        hit = next((folder / name for folder in cache_dirs() if (folder / name).is_file()), None)
        if hit is None:
            missing.append((platform, name))
        else:
            found[platform] = hit
    if missing:
        folder = next((f for f in cache_dirs() if writable(f)), None)
        if folder is None:
            raise OSError(f"no writable folder for the loop libraries among {', '.join(map(str, cache_dirs()))}")
        with ThreadPoolExecutor(max_workers=max(1, min(len(missing), os.cpu_count() or 1))) as pool:
            built = list(pool.map(lambda item: _compile(sources, fmi_version, item[0], folder, item[1], identifier),
                                  missing))
        found.update({platform: path for (platform, _), path in zip(missing, built)})
    return {platform: found[platform] for platform in platforms}
