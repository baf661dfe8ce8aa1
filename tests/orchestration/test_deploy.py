"""``tcpa-fmi deploy``: the deployed packages compute what the FMUs compute, bit for bit, from the same sources.

- every deployable model's ``model.c`` and core files are byte-identical to its FMU's ``sources/``;
- each of the six controllers, deployed for the host, compiled with its own small C driver and stepped on the
  FMU's recorded input trace (``fmus/<Name>/<Name>_in.csv`` held over 1 ms steps), gives the FMU's outputs
  bit for bit (the FMU stepped through FMI 2.0 in the co-simulation's order: set inputs, get outputs, step);
- (slow) the on-target closed loop of ``ch3_2_step`` PI-AW 6 % on QEMU's mps2-an500 (Cortex-M7) and
  mps2-an386 (Cortex-M4F): ``plant.y`` and ``controller.u`` equal the scenario's CSV bit for bit;
- bad requests: exit 2 through the CLI, a clear message, nothing written.
"""

from __future__ import annotations

import csv
import os
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.fmu.build import load_interface
from tcpa_fmi.fmu.native_build import run_zig
from tcpa_fmi.locations import fmu_sources_dir
from tcpa_fmi.orchestration.deploy import DEPLOYABLE, DeployError, deploy
from tcpa_fmi.orchestration.deploy.package import CONTROLLERS, core_files
from tests.fmus.fmu_stepper import FmuStepper

REQUIRE_QEMU = os.environ.get("TCPA_FMI_REQUIRE_QEMU") == "1"
"""Set by .ci/run where apt can install qemu-system-arm: a missing emulator is then a failure, not a skip."""

DRIVER = r"""#include <stdio.h>
#include <stdlib.h>
#include "tcpa_NAME.h"
static tcpa_NAME model;
/* argv: input file (n x N_INPUTS doubles), output file (n x N_OUTPUTS doubles), n */
int main(int argc, char **argv) {
    double in[TCPA_NAME_N_INPUTS + 1], out[TCPA_NAME_N_OUTPUTS + 1];
    FILE *fin, *fout;
    long k, n;
    int code;
    if (argc != 4) return 2;
    fin = fopen(argv[1], "rb");
    fout = fopen(argv[2], "wb");
    n = atol(argv[3]);
    if (!fin || !fout) return 3;
    if ((code = tcpa_NAME_init(&model)) != 0) {
        fprintf(stderr, "init %d: %s\n", code, tcpa_NAME_message(&model));
        return 10 + code;
    }
    for (k = 0; k < n; k++) {
        if (fread(in, sizeof(double), TCPA_NAME_N_INPUTS, fin) != TCPA_NAME_N_INPUTS) return 4;
        if ((code = tcpa_NAME_step(&model, in, out)) != 0) {
            fprintf(stderr, "step %ld: %d %s\n", k, code, tcpa_NAME_message(&model));
            return 20 + code;
        }
        fwrite(out, sizeof(double), TCPA_NAME_N_OUTPUTS, fout);
    }
    fclose(fout);
    return 0;
}
"""


def input_trace(name: str, inputs: list[str], h: float) -> np.ndarray:
    """The FMU's recorded input trace held over steps of h [s], to 1 s after its last row: (steps, inputs)."""
    with open(fmu_sources_dir() / name / f"{name}_in.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    times = np.array([float(r["time"]) for r in rows])
    n = int(round((times[-1] + 1.0) / h))
    trace = np.zeros((n, len(inputs)))
    for k in range(n):
        row = rows[int(np.searchsorted(times, k * h + 1e-12, side="right")) - 1]
        trace[k] = [float(row[i]) for i in inputs]
    return trace


def fmu_outputs(fmu: Path, inputs: list[str], outputs: list[str], trace: np.ndarray, h: float) -> np.ndarray:
    """The native FMU's outputs at each t_k = k h: inputs set, outputs got, then a step (cosim.c's order)."""
    stepper = FmuStepper(fmu)
    try:
        result = np.zeros((len(trace), len(outputs)))
        for k, values in enumerate(trace):
            stepper.set(dict(zip(inputs, map(float, values))))
            result[k] = stepper.get(*outputs)
            stepper.fmu.doStep(currentCommunicationPoint=0.0 + k * h, communicationStepSize=h)
        return result
    finally:
        stepper.close()


@pytest.mark.parametrize("name", DEPLOYABLE)
def test_deployed_sources_are_the_fmus(name, native_fmu_dir, tmp_path):
    package = deploy(load_interface(fmu_sources_dir() / name).preset[0], "host", tmp_path / name, fmu=name)
    with zipfile.ZipFile(native_fmu_dir / f"{name}.fmu") as zf:
        sources = {Path(n).name: zf.read(n) for n in zf.namelist() if n.startswith("sources/")}
    shared = {"model.c", *(p.name for p in core_files())}
    assert shared <= set(sources), "the FMU's sources/ lack a core file"
    for file in shared:
        assert (package / file).read_bytes() == sources[file], file
    # the generated model_interface.h is the FMU's but for the deployed layer's switch
    ours = (package / "model_interface.h").read_text()
    assert "#define TCPA_FREESTANDING" in ours
    assert "MODEL_GUID" in ours and "typedef struct" in ours


@pytest.mark.parametrize("name", CONTROLLERS)
def test_deployed_controller_steps_as_the_fmu_bit_for_bit(name, native_fmu_dir, tmp_path):
    interface = load_interface(fmu_sources_dir() / name)
    package = deploy(interface.preset[0], "host", tmp_path / "package", fmu=name)
    inputs = [v.name for v in interface.variables if v.causality == "input"]
    outputs = [v.name for v in interface.variables if v.causality == "output"]
    header = (package / f"tcpa_{name}.h").read_text()
    ts_literal = next(line.split()[2] for line in header.splitlines() if line.startswith(f"#define TCPA_{name}_TS "))
    h = float.fromhex(ts_literal)
    driver = tmp_path / "driver.c"
    driver.write_text(DRIVER.replace("NAME", name))
    exe = tmp_path / "driver"
    built = run_zig(["cc", "-target", "x86_64-linux-gnu", "-std=c99", "-O2", "-ffp-contract=off", "-I", str(package),
                     "-o", str(exe), str(driver), *map(str, sorted(package.glob("*.c"))), "-lm"])
    assert built.returncode == 0, built.stderr
    trace = input_trace(name, inputs, h)
    (tmp_path / "in.bin").write_bytes(trace.astype("<f8").tobytes())
    ran = subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin"), str(len(trace))],
                         capture_output=True, text=True)
    assert ran.returncode == 0, ran.stderr
    ours = np.frombuffer((tmp_path / "out.bin").read_bytes(), dtype="<f8").reshape(len(trace), len(outputs))
    theirs = fmu_outputs(native_fmu_dir / f"{name}.fmu", inputs, outputs, trace, h)
    assert np.ptp(theirs, axis=0).max() > 0.0, "the trace moves no output: nothing compared"
    differ = np.argwhere(ours.view(np.uint64) != theirs.view(np.uint64))
    assert len(differ) == 0, (f"{len(differ)} of {ours.size} values differ, first at step {differ[0][0]} "
                              f"{outputs[differ[0][1]]}: {ours[tuple(differ[0])]!r} vs {theirs[tuple(differ[0])]!r}")


def test_deploy_refuses_bad_requests_and_writes_nothing(tmp_path, capsys):
    from tcpa_fmi.orchestration.cli import main

    cases = [(["ch3_2", "--target", "host", "-o", str(tmp_path / "a")], "needs --fmu"),
             (["ch3_2", "--fmu", "TcpaLabPlant", "--target", "host", "-o", str(tmp_path / "b")], "not a deployable"),
             (["ch3_2", "--fmu", "PiController", "--target", "cortex-m0", "-o", str(tmp_path / "c")],
              "invalid choice"),
             (["ch3_2", "--fmu", "PiController", "--target", "host", "--set", "Kq=1", "-o", str(tmp_path / "d")],
              "no parameter 'Kq'")]
    for argv, message in cases:
        if message == "invalid choice":
            with pytest.raises(SystemExit) as exited:
                main(["deploy", *argv])
            assert exited.value.code == 2
        else:
            assert main(["deploy", *argv]) == 2, argv
            assert message in capsys.readouterr().err, argv
        assert not Path(argv[argv.index("-o") + 1]).exists(), argv
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "keep.txt").write_text("mine")
    with pytest.raises(DeployError, match="not an empty folder"):
        deploy("ch3_2", "host", tmp_path / "used", fmu="PiController")
    assert sorted(p.name for p in (tmp_path / "used").iterdir()) == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["used"], "a staging folder was left behind"


def qemu_or_skip():
    if shutil.which("qemu-system-arm"):
        return
    if REQUIRE_QEMU:
        pytest.fail("qemu-system-arm is not installed although .ci/run could install it (TCPA_FMI_REQUIRE_QEMU=1)")
    pytest.skip("qemu-system-arm is not installed (Debian: apt-get install qemu-system-arm)")


@pytest.fixture(scope="module")
def scenario_csv(tmp_path_factory, native_fmu_dir) -> list[dict[str, str]]:
    """The rows of ``ch3_2_step``'s case PI-AW 6 %, run by ``tcpa_fmi.run`` on the session's native FMUs."""
    import tcpa_fmi

    out = tmp_path_factory.mktemp("ch3_2_step")
    tcpa_fmi.run("ch3_2_step", cases=["controller-PI-AW_amplitude-6"], out=out, fmu_dir=native_fmu_dir)
    with open(out / "ch3_2_step" / "controller-PI-AW_amplitude-6.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
@pytest.mark.parametrize("target", ["cortex-m7", "cortex-m4f"])
def test_on_target_loop_equals_the_scenario_bit_for_bit(target, scenario_csv):
    from tcpa_fmi.orchestration.deploy.qemu import run_loop

    qemu_or_skip()
    got = run_loop(target)
    assert [k for k, _, _ in got] == list(range(len(scenario_csv))) and len(got) == 20001
    differ = [(k, y, u, row["plant.y"], row["controller.u"]) for (k, y, u), row in zip(got, scenario_csv)
              if (y, u) != (float(row["plant.y"]), float(row["controller.u"]))
              or struct.pack("<dd", y, u) != struct.pack("<dd", float(row["plant.y"]), float(row["controller.u"]))]
    assert not differ, f"{len(differ)} points differ, the first: {differ[0]}"
    assert max(y for _, y, _ in got) > 5.9, "the loop did not follow the 6 % step"
