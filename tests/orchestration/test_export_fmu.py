"""``tcpa-fmi export-fmu``: one case of a scenario as one co-simulation FMU, run by FMPy without tcpa-fmi.

The loop FMU's C master runs the communication step of ``orchestration/master.py``,
so FMPy simulating the loop FMU in a venv that has only fmpy, numpy and scipy
must give the CSV ``tcpa-fmi run`` writes for the case, bit for bit, with FMI 2.0
and with FMI 3.0 components (the FMI 3.0 builds compute what the FMI 2.0 ones do).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, instantiate_fmu, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from tcpa_fmi.orchestration.cli import main
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.export_fmu import export_fmu
from tcpa_fmi.orchestration.export_fmu.export import host_folder, select_platforms
from tcpa_fmi.orchestration.plan import ExportOptionError, dropped_components
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.runner import run_scenario
from tcpa_fmi.orchestration.scenario import Event, load_scenario
from tcpa_fmi.fmu.build import load_slave_class, resolve_parameters
from tcpa_fmi.fmu.native_build import FMI3_PLATFORMS, PLATFORMS_OF, build_native_fmu
from tests.conftest import REPO

CASES = {  # scenario -> (case, stop time of the FMPy run [s])
    "ch3_2_step": ("controller-PI-AW_amplitude-4", 20.0),
    "ch3_3_dob": ("controller-PI+DOB_amplitude-2", 90.0),  # the whole run: the plant changes at 45 s
    "ch4_3_arm": ("controller-PI-AW", 20.0),
}
RUNS = [(scenario, fmi) for scenario in CASES for fmi in (2, 3)]
RUN_IDS = [f"{scenario}-fmi{fmi}" for scenario, fmi in RUNS]


def one_case(scenario, case_name: str):
    """``scenario`` with each axis cut to the label of ``case_name``: `tcpa-fmi run` then runs just that case."""
    names = list(scenario.axes)
    for labels in itertools.product(*(scenario.axes[n] for n in names)):
        if "_".join(f"{n}-{label}" for n, label in zip(names, labels)) == case_name:
            return dataclasses.replace(scenario, axes={n: {k: scenario.axes[n][k]} for n, k in zip(names, labels)})
    raise KeyError(case_name)


@pytest.fixture(scope="module")
def build_dir(native_fmu_dir, tmp_path_factory) -> Path:
    """A build folder laid out as `tcpa-fmi build` writes it, for the FMUs of CASES: the session's native FMI 2.0
    FMUs and FMI 3.0 builds of the same sources (x86_64-linux only, the platform the tests run on)."""
    out = tmp_path_factory.mktemp("export_build")
    names = sorted({c.fmu for s in CASES for c in load_scenario(s).components.values()})
    for name in names:
        (out / f"{name}.fmu").symlink_to(native_fmu_dir / f"{name}.fmu")
        source = REPO / "fmus" / name
        slave = load_slave_class(source)
        build_native_fmu(source, out / "fmi3", slave, resolve_parameters(slave), platforms=FMI3_PLATFORMS[:1],
                         fmi_version=3)
    return out


@pytest.fixture(scope="module")
def scenario_csvs(build_dir, tmp_path_factory) -> dict[str, Path]:
    """scenario -> the case's CSV as `tcpa-fmi run` writes it (tcpa_fmi.orchestration.runner, native loop)."""
    out = tmp_path_factory.mktemp("runs")
    for scenario, (case, _) in CASES.items():
        run_scenario(one_case(load_scenario(scenario), case), build_dir, out, figures=False)
    return {scenario: out / scenario / f"{case}.csv" for scenario, (case, _) in CASES.items()}


@pytest.fixture(scope="module")
def loop_fmus(build_dir, tmp_path_factory) -> dict[tuple[str, int], Path]:
    """(scenario, FMI version) -> the loop FMU of the case, written by the command line for this machine only
    (`--platform host`; the binaries of every platform: test_export_carries_the_loop_binary_of_every_platform)."""
    out = tmp_path_factory.mktemp("loops")
    fmus = {}
    for scenario, fmi in RUNS:
        path = out / f"{scenario}_fmi{fmi}.fmu"
        code = main(["export-fmu", scenario, "--case", CASES[scenario][0], "-o", str(path), "--fmi", str(fmi),
                     "--fmu-dir", str(build_dir), "--platform", "host"])
        assert code == 0
        fmus[scenario, fmi] = path
    return fmus


BARE_SCRIPT = """
import json, sys
import numpy as np
from fmpy import simulate_fmu
runs, out = json.loads(sys.argv[1]), sys.argv[2]
try:
    import tcpa_fmi  # noqa: F401
    found = True
except ImportError:
    found = False
arrays = {}
for key, (fmu, stop, step) in runs.items():
    result = simulate_fmu(fmu, stop_time=stop, output_interval=step)
    for name in result.dtype.names:
        arrays[key + "|" + name] = result[name]
np.savez(out, **arrays)
print(json.dumps({"tcpa_fmi_importable": found}))
"""


@pytest.fixture(scope="module")
def bare_results(bare_python, loop_fmus, tmp_path_factory) -> tuple[dict, dict[str, np.ndarray]]:
    """Every loop FMU simulated by FMPy's simulate_fmu in the venv without tcpa-fmi, one row per scenario step."""
    folder = tmp_path_factory.mktemp("bare")  # the working folder: not the checkout, whose tcpa_fmi python -c would see
    out = folder / "results.npz"
    runs = {f"{s}|{fmi}": (str(path), CASES[s][1], load_scenario(s).step_size) for (s, fmi), path in loop_fmus.items()}
    done = subprocess.run([str(bare_python), "-c", BARE_SCRIPT, json.dumps(runs), str(out)], capture_output=True,
                          text=True, timeout=300, cwd=folder)
    assert done.returncode == 0, done.stderr[-3000:]
    data = np.load(out)
    return json.loads(done.stdout.strip().splitlines()[-1]), {key: data[key] for key in data.files}


# ---- the proof: FMPy without tcpa-fmi reproduces the scenario's CSV ------------------------------------


@pytest.mark.parametrize("scenario, fmi", RUNS, ids=RUN_IDS)
def test_fmpy_without_tcpa_fmi_reproduces_the_scenario_csv_exactly(scenario, fmi, bare_results, scenario_csvs):
    info, arrays = bare_results
    assert not info["tcpa_fmi_importable"]
    reference = read_csv(scenario_csvs[scenario])
    stop = CASES[scenario][1]
    rows = int(round(stop / load_scenario(scenario).step_size)) + 1
    names = [key.split("|")[2] for key in arrays if key.startswith(f"{scenario}|{fmi}|")]
    assert names == list(reference.dtype.names)  # the CSV's columns, in its order
    for name in reference.dtype.names:
        simulated = arrays[f"{scenario}|{fmi}|{name}"]
        assert simulated.shape == (rows,)
        np.testing.assert_array_equal(simulated, reference[name][:rows], err_msg=f"{scenario} FMI {fmi}: {name}")


def test_plain_fmpy_simulate_command_steps_the_loop_by_its_output_interval(bare_python, loop_fmus, scenario_csvs,
                                                                          tmp_path):
    """`fmpy simulate loop.fmu --stop-time 20`: FMPy doubles the 1 ms step to 32 ms (at most 1000 points); the loop
    FMU runs 32 scenario steps per call, and each row is the CSV's row at that time."""
    out = tmp_path / "out.csv"
    fmpy = bare_python.with_name("fmpy")
    done = subprocess.run([str(fmpy), "simulate", str(loop_fmus["ch3_2_step", 2]), "--stop-time", "20",
                           "--output-file", str(out)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    simulated, reference = read_csv(out), read_csv(scenario_csvs["ch3_2_step"])
    assert len(simulated) == 626
    for name in reference.dtype.names:
        np.testing.assert_array_equal(simulated[name], reference[name][::32][:626], err_msg=name)


@pytest.mark.parametrize("scenario, fmi", RUNS, ids=RUN_IDS)
def test_loop_fmu_validates_and_carries_binaries_sources_and_components(scenario, fmi, loop_fmus):
    path = loop_fmus[scenario, fmi]
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion == f"{fmi}.0" and md.coSimulation.modelIdentifier == f"{scenario}_loop"
    names = zipfile.ZipFile(path).namelist()
    [host] = [p for p in PLATFORMS_OF[fmi] if p.folder == host_folder(fmi)]
    assert [n for n in names if n.startswith("binaries/")] == [f"binaries/{host.folder}/{scenario}_loop{host.suffix}"]
    assert {"sources/loop.c", "sources/loop_plan.c", "sources/loop_plan.h", "sources/cosim.c", "sources/cosim.h",
            "sources/model_interface.h", f"sources/fmi{fmi}_runtime.c", "sources/instance.c"} <= set(names)
    assert not [n for n in names if n.startswith("resources/") and n.count("/") == 1]  # the plan is compiled in
    for component in load_scenario(scenario).components.values():
        assert f"resources/{component.fmu}/modelDescription.xml" in names


@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_loop_model_description_declares_a_fixed_step_co_simulation_without_state(fmi, loop_fmus, build_dir):
    """The loop FMU's description (written by the native FMUs' generator): co-simulation only, no FMU state, steps
    that are whole multiples of the scenario's, and each output described as its component variable is, unit once."""
    path = loop_fmus["ch3_2_step", fmi]
    md = read_model_description(str(path))
    cs = md.coSimulation
    assert md.modelExchange is None and not cs.canHandleVariableCommunicationStepSize
    assert not cs.canGetAndSetFMUstate and not cs.canSerializeFMUstate
    assert md.defaultExperiment.stepSize == "0.001" and md.modelName == f"ch3_2_step_{CASES['ch3_2_step'][0]}"
    if fmi == 3:
        assert float(cs.fixedInternalStepSize) == 0.001
    component = read_model_description(str((build_dir if fmi == 2 else build_dir / "fmi3") / "TcpaPlant.fmu"))
    [y] = [v for v in component.modelVariables if v.name == "y"]
    [loop_y] = [v for v in md.modelVariables if v.name == "plant.y"]
    assert loop_y.description == f"plant (TcpaPlant): {y.description}" and loop_y.unit == y.unit == "%"


@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_exporting_the_same_case_twice_gives_the_same_bytes(fmi, build_dir, tmp_path):
    paths = [tmp_path / f"{i}.fmu" for i in range(2)]
    for path in paths:
        export_fmu(load_scenario("ch3_3_dob"), CASES["ch3_3_dob"][0], build_dir, path, fmi,
                   platforms=select_platforms(load_scenario("ch3_3_dob"), ["host"], fmi))
    assert paths[0].read_bytes() == paths[1].read_bytes()


@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_export_carries_the_loop_binary_of_every_platform(fmi, build_dir, tmp_path):
    """Without --platform the loop FMU holds its C master compiled for every platform of the FMI version (the
    cross-compiled set of the native FMUs: Linux, Windows, macOS x86_64, and for FMI 3.0 macOS aarch64)."""
    path = tmp_path / "loop.fmu"
    assert main(["export-fmu", "ch3_2_step", "--case", CASES["ch3_2_step"][0], "-o", str(path), "--fmi", str(fmi),
                 "--fmu-dir", str(build_dir)]) == 0
    assert validate_fmu(str(path)) == []
    names = zipfile.ZipFile(path).namelist()
    binaries = sorted(n for n in names if n.startswith("binaries/"))
    assert binaries == sorted(f"binaries/{p.folder}/ch3_2_step_loop{p.suffix}" for p in PLATFORMS_OF[fmi])
    assert len(binaries) == (3 if fmi == 2 else 4)
    with zipfile.ZipFile(path) as zf:
        magic = {name.split("/")[1]: zf.read(name)[:4] for name in binaries}
    elf, pe, macho = b"\x7fELF", b"MZ", b"\xcf\xfa\xed\xfe"  # ELF, PE, 64-bit Mach-O (little endian)
    for folder, head in magic.items():
        expected = elf if "linux" in folder else macho if "darwin" in folder else pe
        assert head.startswith(expected), (folder, head)


def test_scenario_event_is_carried_inside_the_loop_fmu(bare_results, build_dir):
    """ch3_3_dob switches the plant to forced air at 45 s: the loop FMU applies it (the exact match above runs
    to 90 s); here, that it matters: without the event the run leaves the loop FMU's after 45 s."""
    _, arrays = bare_results
    scenario = one_case(load_scenario("ch3_3_dob"), CASES["ch3_3_dob"][0])
    with Master(dataclasses.replace(scenario, events=()), build_dir) as master:
        without = master.run_case(scenario.cases()[0])
    y = arrays["ch3_3_dob|2|plant.y"]
    np.testing.assert_array_equal(y[:45001], without["plant.y"][:45001])
    assert np.max(np.abs(y[45001:] - without["plant.y"][45001:])) > 0.01  # [%]; the DOB holds it to 0.03


def test_steps_off_the_scenario_grid_are_refused_with_a_message(loop_fmus):
    """A step is a whole multiple of the scenario's 1 ms at the loop's own time; anything else is fmi2Error, logged
    (after which the importer resets: FMI 2.0 allows nothing else)."""
    path = loop_fmus["ch3_2_step", 2]
    md = read_model_description(str(path))
    messages = []
    fmu = instantiate_fmu(extract(str(path)), md, fmi_type="CoSimulation",
                          logger=lambda *args: messages.append(args[-1].decode()))
    for t, h in ((0.0, 0.0015), (0.5, 0.001)):
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        fmu.reset()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.004)  # four scenario steps
    assert fmu.getReal([0])[0] == 0.0  # reference.r before its step at 1 s
    fmu.terminate()
    fmu.freeInstance()
    assert any("0.0015 s is not a whole multiple of the scenario's communication step 0.001 s" in m for m in messages)
    assert any("currentCommunicationPoint = 0.5 s, but the loop is at 0 s" in m for m in messages)


def test_loop_fmu_is_co_simulation_only_and_refuses_the_fmu_state(loop_fmus):
    """The runtime's switches of the loop FMU: MODEL_CS_ONLY refuses model exchange, MODEL_HAS_INSTANCE_HOOKS the
    FMU state (its component instances cannot be copied as bytes), each with a message."""
    from ctypes import byref

    from fmpy import calloc, free
    from fmpy.fmi2 import (FMU2Model, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    path = loop_fmus["ch3_2_step", 2]
    md = read_model_description(str(path))
    unzipped = extract(str(path))
    messages = []
    # Our own callbacks, alive for the call: FMPy's default ones reach the Python logger through the one global
    # pointer of its logger proxy, which the last addLoggerProxy (another test's, since collected) set.
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda *args: messages.append(args[-1].decode()))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    model = FMU2Model(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier)
    with pytest.raises(Exception, match="Failed to instantiate"):
        model.instantiate(loggingOn=True, callbacks=callbacks)
    assert any("the FMU is co-simulation only" in m for m in messages), messages
    fmu = instantiate_fmu(unzipped, md, fmi_type="CoSimulation",
                          logger=lambda *args: messages.append(args[-1].decode()))
    with pytest.raises(FMICallException):
        fmu.getFMUstate()
    fmu.freeInstance()
    assert any("the FMU state is not supported (canGetAndSetFMUstate=false)" in m for m in messages)


# ---- --input ---------------------------------------------------------------------------------------------


def _drive(path: Path, inputs: dict[str, np.ndarray], outputs: list[str], h: float, n: int, fmi: int) -> np.ndarray:
    """The loop FMU driven as a Gauss-Seidel importer drives it: at each t_k set the inputs, read, step."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = instantiate_fmu(extract(str(path)), md, fmi_type="CoSimulation")
    if fmi == 2:
        fmu.setupExperiment(startTime=0.0, stopTime=n * h)
        fmu.enterInitializationMode()
        set_real, get_real = fmu.setReal, fmu.getReal
    else:
        fmu.enterInitializationMode(startTime=0.0, stopTime=n * h)
        set_real, get_real = fmu.setFloat64, fmu.getFloat64
    rows = []
    for k in range(n + 1):
        set_real([vr[name] for name in inputs], [float(values[k]) for values in inputs.values()])
        if k == 0:
            fmu.exitInitializationMode()
        rows.append(get_real([vr[name] for name in outputs]))
        if k < n:
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    fmu.terminate()
    fmu.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
def test_input_replaces_the_reference_and_keeps_the_results(fmi, build_dir, scenario_csvs, tmp_path):
    """--input controller.r: the Reference is left out, r comes in; fed the Reference's r it gives the CSV exactly."""
    path = tmp_path / "servo.fmu"
    assert main(["export-fmu", "ch3_2_step", "--case", CASES["ch3_2_step"][0], "--input", "controller.r",
                 "-o", str(path), "--fmi", str(fmi), "--fmu-dir", str(build_dir), "--platform", "host"]) == 0
    md = read_model_description(str(path))
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["controller.r"]
    outputs = [u.variable.name for u in md.outputs]
    assert outputs == ["plant.y", "controller.v", "controller.u", "controller.u_c"]  # the CSV's, but reference.r
    depends = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert depends == {"plant.y": [], "controller.v": ["controller.r"], "controller.u": ["controller.r"],
                       "controller.u_c": ["controller.r"]}
    reference = read_csv(scenario_csvs["ch3_2_step"])
    h, n = 0.001, 20000
    rows = _drive(path, {"controller.r": reference["reference.r"]}, outputs, h, n, fmi)
    for j, name in enumerate(outputs):
        np.testing.assert_array_equal(rows[:, j], reference[name][:n + 1], err_msg=name)


@pytest.mark.parametrize("scenario, inputs, dropped", [
    ("ch3_2_step", ["controller.r"], ["reference"]),
    ("ch3_2_step", ["plant.v"], ["reference", "controller"]),
    ("ch3_2_step", ["controller.y"], ["plant"]),
    ("ch4_3_arm", ["actuator1.v", "actuator2.v"], ["reference", "controller"]),
    ("ch4_3_arm", ["arm.f1"], ["actuator1"]),
], ids=["reference", "controller-and-reference", "plant", "arm-kept-downstream", "one-actuator"])
def test_components_that_only_fed_the_inputs_are_left_out(scenario, inputs, dropped):
    assert dropped_components(load_scenario(scenario), inputs) == dropped


def test_event_on_an_input_made_a_loop_input_is_refused(build_dir, tmp_path):
    scenario = dataclasses.replace(load_scenario("ch3_2_step"), events=(Event(3.0, {"controller.r": 2.0}),))
    with pytest.raises(ScenarioError, match=r"events\[0\].*ch3_2_step.*t = 3 s sets controller.r"):
        export_fmu(scenario, None, build_dir, tmp_path / "x.fmu", inputs=["controller.r"])
    assert not (tmp_path / "x.fmu").exists()


@pytest.mark.parametrize("args, message", [
    (["--case", "PI-7"], "--case = 'PI-7': no such case of scenario ch3_2_step"),
    (["--input", "controller"], "--input = 'controller': must be COMPONENT.VARIABLE"),
    (["--input", "observer.r"], "--input = 'observer.r': unknown component 'observer'"),
    (["--input", "controller.q"], "--input = 'controller.q': FMU PiController has no variable 'q'"),
    (["--input", "controller.v"], "--input = 'controller.v': v is not an input of controller"),
    (["--input", "controller.r", "controller.r"], "--input = 'controller.r': given twice"),
    (["--input", "controller.r", "plant.v"], "--input = 'controller.r': component controller would be left out"),
    (["--platform", "x86_64-linux"], "--platform = 'x86_64-linux': not a platform of the FMI 2.0 loop FMU "
                                     "(platforms: linux64, win64, darwin64, or host)"),
    (["--platform", "linux64", "--fmi", "3"], "--platform = 'linux64': not a platform of the FMI 3.0 loop FMU "
                                              "(platforms: x86_64-linux, x86_64-windows, x86_64-darwin, "
                                              "aarch64-darwin, or host)"),
], ids=["case", "no-dot", "component", "variable", "output", "twice", "owner-left-out", "platform-fmi2",
        "platform-fmi3"])
def test_malformed_option_exits_2_naming_option_and_value(args, message, build_dir, tmp_path, capsys):
    out = tmp_path / "x.fmu"
    code = main(["export-fmu", "ch3_2_step", "-o", str(out), "--fmu-dir", str(build_dir), *args])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(ExportOptionError):
        if args[0] == "--platform":
            select_platforms(load_scenario("ch3_2_step"), args[1:2], int(args[3]) if len(args) > 2 else 2)
        export_fmu(load_scenario("ch3_2_step"), args[1] if args[0] == "--case" else None, build_dir, out,
                   inputs=args[1:] if args[0] == "--input" else ())
