"""Source FMUs link together: the ``sources/`` of several native FMUs compile into one program.

Each FMU's ``sources/`` (as shipped in the built FMU) is compiled with its own
``-DFMI2_FUNCTION_PREFIX=<Name>_`` (or ``-DFMI3_FUNCTION_PREFIX``): every name
with external linkage must then carry the prefix, so no two FMUs define the
same symbol.  TcpaPlant, PiController and Reference, linked with
``c_importer/linked_loop.c`` into one executable, run the ch3_2 PI-AW 6 %
closed loop through their prefixed functions and reproduce ``plant.y`` of the
scenario's reference result exactly.  Without a prefix, the binaries export the
standard FMI functions and nothing else.
"""

from __future__ import annotations

import itertools
import platform
import shutil
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.scenario import find_case, load_scenario
from tcpa_fmi.orchestration.validation import REFERENCE_RESULTS, decimate
from tcpa_fmi.fmu.build import fmu_sources
from tcpa_fmi.fmu.native_build import fmi2_headers_dir, run_zig, source_files
from tests.conftest import REPO
from tests.fmus.test_reproducible_build import fmi3_build  # noqa: F401  (the FMI 3.0 build fixture)

NATIVE = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]
LINKED_LOOP = Path(__file__).parent / "c_importer" / "linked_loop.c"
SCENARIO, CASE = "ch3_2_step", "controller-PI-AW_amplitude-6"
LINKED = ("TcpaPlant", "PiController", "Reference")
COMPILE = ("-target", "x86_64-linux-gnu", "-mcpu=baseline", "-std=c99", "-O2", "-ffp-contract=off", "-Wall",
           "-Wno-unused-function")
"""The recipe of fmus/README.md: plain C99, no fused multiply-add, the baseline x86-64 CPU."""
STANDARD_PREFIX = {2: "fmi2", 3: "fmi3"}
MODEL_FILES = ["model_interface.c", "model.c"]
"""The C files of one FMU's own; the others are the runtime every FMU shares."""

pytestmark = pytest.mark.skipif(not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")),
                                reason="the linked program runs here, on x86_64 Linux")


def _zig_cc(*args: str) -> None:
    result = run_zig(["cc", *args])
    assert result.returncode == 0, result.stderr


def _sources(fmu: Path, dest: Path) -> Path:
    """The FMU's ``sources/`` folder, extracted into ``dest``."""
    with zipfile.ZipFile(fmu) as zf:
        for name in zf.namelist():
            if name.startswith("sources/"):
                zf.extract(name, dest)
    return dest / "sources"


def _compile_prefixed(fmu: Path, name: str, fmi_version: int, out: Path, files=None) -> list[Path]:
    """Object files of the FMU's sources (``files``, default all its C files) compiled with its prefix ``<name>_``."""
    sources = _sources(fmu, out / name)
    files = source_files(name, fmi_version) if files is None else files
    objects = [out / name / (Path(source).stem + ".o") for source in files]
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda pair: _zig_cc(*COMPILE, f"-DFMI{fmi_version}_FUNCTION_PREFIX={name}_", "-I", str(sources),
                                           "-c", str(sources / pair[0]), "-o", str(pair[1])), zip(files, objects)))
    return objects


def _defined_globals(objects: list[Path]) -> list[str]:
    """The external symbols the object files define (nm)."""
    result = subprocess.run(["nm", "-g", "--defined-only", *map(str, objects)], capture_output=True, text=True,
                            check=True)
    return [line.split()[-1] for line in result.stdout.splitlines() if line.strip() and not line.endswith(":")]


needs_nm = pytest.mark.skipif(shutil.which("nm") is None, reason="needs nm (binutils) to list the symbols")


@pytest.fixture(scope="module")
def linked_objects(native_fmu_dir, tmp_path_factory) -> dict[str, list[Path]]:
    """The object files of TcpaPlant, PiController and Reference, each compiled with its prefix."""
    out = tmp_path_factory.mktemp("linked")
    return {name: _compile_prefixed(native_fmu_dir / f"{name}.fmu", name, 2, out) for name in LINKED}


@needs_nm
@pytest.mark.parametrize("fmi_version", [2, 3], ids=["fmi2", "fmi3"])
def test_every_external_symbol_of_the_prefixed_runtime_carries_the_prefix(native_fmu_dir, fmi3_build, tmp_path,
                                                                          fmi_version):
    fmu = (native_fmu_dir if fmi_version == 2 else fmi3_build) / "TcpaPlant.fmu"
    runtime = [f for f in source_files("TcpaPlant", fmi_version) if f not in MODEL_FILES]
    symbols = _defined_globals(_compile_prefixed(fmu, "TcpaPlant", fmi_version, tmp_path, runtime))
    assert f"TcpaPlant_{STANDARD_PREFIX[fmi_version]}DoStep" in symbols
    assert "TcpaPlant_tcpa_instantiate" in symbols
    assert [s for s in symbols if not s.startswith("TcpaPlant_")] == []


@needs_nm
@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_every_external_symbol_of_a_prefixed_model_carries_the_prefix(native_fmu_dir, fmi3_build, tmp_path, name):
    """model.c and the generated model_interface.c (the same in both FMI versions' sources)."""
    shipped = []
    for build in (native_fmu_dir, fmi3_build):
        with zipfile.ZipFile(build / f"{name}.fmu") as zf:
            shipped.append([zf.read(f"sources/{f}") for f in MODEL_FILES])
    assert shipped[0] == shipped[1]
    symbols = _defined_globals(_compile_prefixed(native_fmu_dir / f"{name}.fmu", name, 2, tmp_path, MODEL_FILES))
    assert {f"{name}_model_configure", f"{name}_TCPA_VARIABLES", f"{name}_MODEL_STATE_SIZE"} <= set(symbols)
    assert [s for s in symbols if not s.startswith(f"{name}_")] == []


@needs_nm
def test_the_linked_fmus_define_no_external_symbol_in_common(linked_objects):
    symbols = {name: set(_defined_globals(objects)) for name, objects in linked_objects.items()}
    assert all(len(found) > 50 for found in symbols.values())
    for first, second in itertools.combinations(LINKED, 2):
        assert symbols[first] & symbols[second] == set(), (first, second)


@needs_nm
@pytest.mark.parametrize("fmi_version", [2, 3], ids=["fmi2", "fmi3"])
def test_without_a_prefix_the_binary_exports_only_the_standard_functions(native_fmu_dir, fmi3_build, tmp_path,
                                                                         fmi_version):
    folder = "linux64" if fmi_version == 2 else "x86_64-linux"
    fmu = (native_fmu_dir if fmi_version == 2 else fmi3_build) / "PiController.fmu"
    with zipfile.ZipFile(fmu) as zf:
        zf.extract(f"binaries/{folder}/PiController.so", tmp_path)
    result = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "binaries" / folder / "PiController.so")],
                            capture_output=True, text=True, check=True)
    exported = [line.split()[-1] for line in result.stdout.splitlines() if line.strip()]
    assert f"{STANDARD_PREFIX[fmi_version]}DoStep" in exported
    assert [s for s in exported if not s.startswith(STANDARD_PREFIX[fmi_version])] == []


def _plan_lines(plan, guids: dict[str, str]) -> list[str]:
    """The plan in the line format of linked_loop.c."""
    def setting(s) -> str:
        value = repr(float(s.value)) if s.type == "R" else str(int(s.value)) if s.type in "IB" else str(s.value)
        return f"{s.type} {s.vr} {value}"

    n_steps = round((plan.stop_time - plan.start_time) / plan.step_size)
    lines = [f"time {plan.start_time!r} {plan.step_size!r} {n_steps}", f"slots {plan.n_slots}"]
    for c in plan.components:
        lines.append(f"component {c.name} {c.fmu} {guids[c.fmu]}")
        lines += [f"start {setting(s)}" for s in c.starts]
        lines += [f"state {p.vr} {p.slot}" for p in c.state]
        lines += [f"input {p.vr} {p.slot}" for p in c.inputs]
        lines += [f"feedthrough {p.vr} {p.slot}" for p in c.feedthrough]
    lines += [f"event {e.k} {e.component} {setting(e.setting)}" for e in plan.events]
    lines += [f"record {o.slot}" for o in plan.outputs]
    return lines


def test_three_prefixed_source_fmus_in_one_executable_reproduce_the_closed_loop_exactly(native_fmu_dir, linked_objects,
                                                                                        tmp_path):
    objects = [obj for name in LINKED for obj in linked_objects[name]]
    exe = tmp_path / "linked_loop"
    linked = " ".join(f"X({name})" for name in LINKED)
    _zig_cc(*COMPILE, "-Wextra", "-Werror", f"-DLINKED_FMUS={linked}", "-I", str(fmi2_headers_dir()),
            "-o", str(exe), str(LINKED_LOOP), *map(str, objects), "-lm")

    scenario = load_scenario(SCENARIO)
    with Master(scenario, native_fmu_dir) as master:
        plan = master.plan(find_case(scenario, CASE))
    guids = {name: read_model_description(str(native_fmu_dir / f"{name}.fmu")).guid for name in LINKED}
    (tmp_path / "plan.txt").write_text("\n".join(_plan_lines(plan, guids)) + "\n", encoding="utf-8")
    run = subprocess.run([str(exe), str(tmp_path / "plan.txt")], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr

    rows = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])
    y = rows[:, [o.name for o in plan.outputs].index("plant.y")]
    reference = read_csv(str(REFERENCE_RESULTS / SCENARIO / f"{CASE}.csv"))
    assert len(y) == round(scenario.stop_time / scenario.step_size) + 1
    assert np.max(reference["plant.y"]) > 5.9  # the loop reached the 6 % step
    np.testing.assert_array_equal(decimate(y), reference["plant.y"])  # bit for bit
