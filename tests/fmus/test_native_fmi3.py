"""The FMI 3.0 build of every native FMU against its FMI 2.0 build, its reference case and FMPy's validation.

Both builds compile the same model.c and instance.c; only the FMI face differs
(``fmus/runtime/fmi3_runtime.c`` vs ``fmi2_runtime.c``), so in co-simulation
the FMI 3.0 FMU must give the FMI 2.0 numbers, and in model exchange (CVode)
the same continuous response, events included.
"""

from __future__ import annotations

import math
import platform
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3Error
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from tcpa_fmi.orchestration.builds import BuildOptionError, targets
from tcpa_fmi.fmu.build import build_native, fmu_sources, load_slave_class
from tcpa_fmi.fmu.native_build import FMI3_PLATFORMS, run_zig
from tests.conftest import REPO, shared_folder
from tests.fmus.fmu_stepper import LoggedFmu

NATIVE = [s.name for s in fmu_sources(REPO / "fmus") if (s / "model.c").is_file()]

# magic numbers of the binaries: ELF, PE (MZ), Mach-O 64 with its CPU type
_BINARY_HEADERS = {
    "x86_64-linux": (b"\x7fELF", None),
    "x86_64-windows": (b"MZ", None),
    "x86_64-darwin": (b"\xcf\xfa\xed\xfe", 0x01000007),
    "aarch64-darwin": (b"\xcf\xfa\xed\xfe", 0x0100000C),
}


def _build_fmi3(out: Path) -> None:
    with ThreadPoolExecutor(max_workers=len(NATIVE)) as pool:  # as build_all: zig_slot bounds the compilers
        list(pool.map(lambda name: build_native(REPO / "fmus" / name, out, fmi_version=3), NATIVE))


@pytest.fixture(scope="module")
def fmi3_fmu_dir(tmp_path_factory) -> Path:
    """Folder holding the native FMI 3.0 ``<Name>.fmu`` of every FMU source with a ``model.c``."""
    return shared_folder(tmp_path_factory, "native_fmi3", _build_fmi3)


def _reference(name):
    folder = REPO / "fmus" / name
    ref = read_csv(folder / f"{name}_ref.csv")
    inputs = folder / f"{name}_in.csv"
    return ref, (read_csv(inputs) if inputs.is_file() else None)


def _simulate(fmu: Path, name: str, fmi_type: str = "CoSimulation", **kwargs):
    """The reference case: CS in 1 ms steps (FMPy's CS steps by the output interval) decimated to the
    reference's rows, as the FMI 2.0 test does; ME with CVode at the reference's interval."""
    ref, inputs = _reference(name)
    interval = float(ref["time"][1] - ref["time"][0])
    options = dict(stop_time=float(ref["time"][-1]), input=inputs, output=list(ref.dtype.names[1:]),
                   fmi_type=fmi_type)
    if fmi_type == "CoSimulation":
        options.update(step_size=0.001, output_interval=0.001)
        return simulate_fmu(str(fmu), **{**options, **kwargs})[::round(interval / 0.001)]
    options.update(solver="CVode", relative_tolerance=1e-8, output_interval=interval)
    return simulate_fmu(str(fmu), **{**options, **kwargs})


# ---- the FMU ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_fmu_passes_fmpy_validation(fmi3_fmu_dir, name):
    fmu = fmi3_fmu_dir / f"{name}.fmu"
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "3.0"
    assert md.modelExchange is not None and md.coSimulation is not None
    for interface in (md.modelExchange, md.coSimulation):
        assert interface.canGetAndSetFMUstate and interface.canSerializeFMUstate
        assert not interface.needsExecutionTool


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_fmu_holds_a_binary_per_platform_and_its_sources(fmi3_fmu_dir, name):
    from lxml import etree

    with zipfile.ZipFile(fmi3_fmu_dir / f"{name}.fmu") as zf:
        for p in FMI3_PLATFORMS:
            magic, cpu = _BINARY_HEADERS[p.folder]
            head = zf.read(f"binaries/{p.folder}/{name}{p.suffix}")[:8]
            assert head.startswith(magic), p.folder
            if cpu is not None:
                assert int.from_bytes(head[4:8], "little") == cpu, p.folder
        build = zf.read("sources/buildDescription.xml")
        listed = [f.get("name") for f in ET.fromstring(build).iter("SourceFile")]
        assert set(listed) == {"model_interface.c", "model.c", "fmi3_runtime.c", "instance.c", "message.c", "core.c",
                                "tcpa_math.c", "lti_block.c"}
        assert all(f"sources/{f}" in zf.namelist() for f in listed)
    import fmpy

    schema = etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3BuildDescription.xsd"))
    assert schema.validate(etree.fromstring(build)), schema.error_log


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_fmu_describes_the_fmi2_interface(native_fmu_dir, fmi3_fmu_dir, name):
    md2 = read_model_description(str(native_fmu_dir / f"{name}.fmu"))
    md3 = read_model_description(str(fmi3_fmu_dir / f"{name}.fmu"))
    assert md3.guid == md2.guid
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
    v2 = {v.valueReference: v for v in md2.modelVariables}
    v3 = {v.valueReference: v for v in md3.modelVariables}
    for vr, a in v2.items():
        b = v3[vr]
        assert (b.name, b.type, b.description, b.causality, b.variability, b.unit) == \
               (a.name, types[a.type], a.description, a.causality, a.variability, a.unit), a.name
        assert str(b.start) == str(a.start), a.name
        assert (b.derivative.name if b.derivative else None) == (a.derivative.name if a.derivative else None)
    extra = sorted((v.name, v.causality) for vr, v in v3.items() if vr not in v2)
    indicators = [(f"z{i + 1}", "local") for i in range(md2.numberOfEventIndicators)]
    assert extra == sorted([("time", "independent"), *indicators])
    assert md3.numberOfEventIndicators == md2.numberOfEventIndicators
    assert md3.numberOfContinuousStates == md2.numberOfContinuousStates

    def dependencies(md):
        return {u.variable.name: sorted(d.name for d in (u.dependencies or [])) for u in md.outputs}

    assert dependencies(md3) == dependencies(md2)
    assert [u.variable.name for u in md3.derivatives] == [u.variable.name for u in md2.derivatives]
    assert {u.variable.name for u in md3.initialUnknowns} == {u.variable.name for u in md2.initialUnknowns}


# ---- co-simulation and model exchange ---------------------------------------------------------------


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_cs_reproduces_the_reference_case_and_the_fmi2_numbers(native_fmu_dir, fmi3_fmu_dir, name):
    ref, _ = _reference(name)
    res3 = _simulate(fmi3_fmu_dir / f"{name}.fmu", name)
    res2 = _simulate(native_fmu_dir / f"{name}.fmu", name)
    assert len(res3) == len(ref)
    for column in ref.dtype.names[1:]:
        span = max(float(np.ptp(ref[column])), 1e-12)
        assert np.max(np.abs(res3[column] - ref[column])) <= 1e-6 * span, column
        scale = max(1.0, float(np.max(np.abs(res2[column]))))
        assert np.max(np.abs(res3[column] - res2[column])) <= 1e-12 * scale, column


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_me_matches_the_fmi2_me_response(native_fmu_dir, fmi3_fmu_dir, name):
    res3 = _simulate(fmi3_fmu_dir / f"{name}.fmu", name, "ModelExchange")
    res2 = _simulate(native_fmu_dir / f"{name}.fmu", name, "ModelExchange")
    np.testing.assert_array_equal(res3["time"], res2["time"])
    for column in res2.dtype.names[1:]:
        span = max(float(np.ptp(res2[column])), 1e-12)
        assert np.max(np.abs(res3[column] - res2[column])) <= 1e-6 * span, column


def test_fmi3_me_finds_the_coil_contact_by_its_event_indicator(native_fmu_dir, fmi3_fmu_dir):
    # contact at half the reference case's largest displacement: a state event on z1 = y_max - y
    ref, _ = _reference("TcpaLabPlant")
    y_max = 0.5 * float(np.max(ref["y_true"]))
    runs = [_simulate(d / "TcpaLabPlant.fmu", "TcpaLabPlant", "ModelExchange", stop_time=10.0,
                      start_values={"y_max": y_max}, output=["y_true", "T"], record_events=True)
            for d in (fmi3_fmu_dir, native_fmu_dir)]
    res3, res2 = runs
    assert read_model_description(str(fmi3_fmu_dir / "TcpaLabPlant.fmu")).numberOfEventIndicators == 1
    assert float(np.max(res3["y_true"])) == pytest.approx(y_max, rel=1e-6)
    np.testing.assert_array_equal(res3["time"], res2["time"])
    for column in ("y_true", "T"):
        span = float(np.ptp(res2[column]))
        assert np.max(np.abs(res3[column] - res2[column])) <= 1e-6 * span, column


# ---- instance handling --------------------------------------------------------------------------------


class LoggedFmu3:
    """An FMI 3.0 instance (CS or ME) whose log messages are recorded."""

    def __init__(self, path: Path, instance_name: str = "bad", model_exchange: bool = False):
        self.messages: list[str] = []
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        cls = FMU3Model if model_exchange else FMU3Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=extract(str(path)),
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, env, status, category, message):
        self.messages.append(message.decode("utf-8"))

    def set(self, name: str, value) -> None:
        var = self.vars[name]
        setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32, "Boolean": self.fmu.setBoolean,
                  "String": self.fmu.setString}[var.type]
        setter([var.valueReference], [value])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getFloat64([self.vars[n].valueReference for n in names])


def _real_parameters(name):
    slave = load_slave_class(REPO / "fmus" / name)
    return [v for v in slave.variables if v.causality == "parameter" and v.type == "Real"]


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_invalid_parameter_fails_with_fmi3error_and_the_fmi2_message(native_fmu_dir, fmi3_fmu_dir, name):
    parameter = _real_parameters(name)[0].name
    fmu2, fmu3 = LoggedFmu(native_fmu_dir / f"{name}.fmu"), LoggedFmu3(fmi3_fmu_dir / f"{name}.fmu")
    try:
        fmu2.set(parameter, math.nan)
        fmu3.set(parameter, math.nan)
        fmu2.fmu.enterInitializationMode()
        fmu3.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as error2:
            fmu2.fmu.exitInitializationMode()
        with pytest.raises(FMICallException) as error3:
            fmu3.fmu.exitInitializationMode()
        assert (error2.value.status, error3.value.status) == (fmi2Error, fmi3Error)
        assert fmu3.messages == fmu2.messages
        assert any(f"bad: invalid parameter: {parameter} = nan" in m for m in fmu3.messages)
    finally:
        fmu2.fmu.freeInstance()
        fmu3.fmu.freeInstance()


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_invalid_tunable_parameter_after_initialisation_is_an_error_as_in_fmi2(native_fmu_dir, fmi3_fmu_dir, name):
    parameter = next(v.name for v in _real_parameters(name) if v.tunable)
    fmu2, fmu3 = LoggedFmu(native_fmu_dir / f"{name}.fmu"), LoggedFmu3(fmi3_fmu_dir / f"{name}.fmu")
    try:
        fmu2.fmu.enterInitializationMode()
        fmu2.fmu.exitInitializationMode()
        fmu3.fmu.enterInitializationMode()
        fmu3.fmu.exitInitializationMode()
        before = fmu3.get(parameter)
        with pytest.raises(FMICallException) as error2:
            fmu2.set(parameter, math.nan)
        with pytest.raises(FMICallException) as error3:
            fmu3.set(parameter, math.nan)
        assert (error2.value.status, error3.value.status) == (fmi2Error, fmi3Error)
        assert fmu3.messages == fmu2.messages and fmu3.messages
        assert fmu3.get(parameter) == before
        with pytest.raises(FMICallException):  # the error state
            fmu3.fmu.doStep(0.0, 0.001)
        assert fmu3.messages[-1].startswith("bad: fmi3DoStep: instance is in the error state after: bad: invalid "
                                            "parameter: ")
        fmu3.fmu.reset()  # and out of it
        fmu3.fmu.enterInitializationMode()
        fmu3.fmu.exitInitializationMode()
        fmu3.fmu.doStep(0.0, 0.001)
    finally:
        fmu2.fmu.freeInstance()
        fmu3.fmu.freeInstance()


def _outputs(fmu: LoggedFmu3) -> list[str]:
    return [v.name for v in fmu.md.modelVariables if v.causality == "output" and v.type == "Float64"]


@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_fmu_state_round_trip(fmi3_fmu_dir, name):
    # the Cross-Check case at 10 ms steps: the FMU state taken after initialisation and at half time,
    # one of them through serialisation, must replay the same outputs
    ref, inputs = _reference(name)
    fmu = LoggedFmu3(fmi3_fmu_dir / f"{name}.fmu", "state")
    outputs, h = _outputs(fmu), 0.01
    steps = int(round(float(ref["time"][-1]) / h))
    names = [v.name for v in fmu.md.modelVariables if v.causality == "input"]

    def run(first, last):
        rows = []
        for k in range(first, last):
            for var in names:
                column = inputs[var] if inputs is not None and var in inputs.dtype.names else None
                fmu.set(var, float(np.interp(k * h, inputs["time"], column)) if column is not None else 0.0)
            fmu.fmu.doStep(k * h, h)
            rows.append(fmu.get(*outputs))
        return np.array(rows)

    try:
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        state = fmu.fmu.getFMUState()
        initial = fmu.fmu.serializeFMUState(state)
        fmu.fmu.freeFMUState(state)
        whole = run(0, steps // 2)
        middle = fmu.fmu.getFMUState()
        whole = np.vstack([whole, run(steps // 2, steps)])
        fmu.fmu.setFMUState(middle)
        np.testing.assert_array_equal(run(steps // 2, steps), whole[steps // 2:])
        fmu.fmu.freeFMUState(middle)
        state = fmu.fmu.deserializeFMUState(initial)
        fmu.fmu.setFMUState(state)
        fmu.fmu.freeFMUState(state)
        np.testing.assert_array_equal(run(0, steps), whole)
        # the outputs that move in the reference case moved: the restored states carry a response
        moving = [i for i, var in enumerate(outputs) if var in ref.dtype.names and np.ptp(ref[var]) > 0]
        assert moving and all(np.ptp(whole[:, i]) > 0 for i in moving)
    finally:
        fmu.fmu.freeInstance()


def test_fmi3_calls_it_does_not_provide_fail_with_a_message(fmi3_fmu_dir):
    fmu = LoggedFmu3(fmi3_fmu_dir / "TcpaPlant.fmu", "plant")

    def initialised():  # each refusal below is an error: out of the error state by reset
        fmu.fmu.reset()
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()

    try:
        fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        calls = {
            "fmi3GetClock": lambda: fmu.fmu.getClock([0]),
            "fmi3EnterConfigurationMode": fmu.fmu.enterConfigurationMode,
            "fmi3GetDirectionalDerivative": lambda: fmu.fmu.getDirectionalDerivative([2], [0], [1.0], 1),
            "fmi3EnterStepMode": fmu.fmu.enterStepMode,
            "fmi3GetOutputDerivatives": lambda: fmu.fmu.getOutputDerivatives([2], [1]),
        }
        for function, call in calls.items():
            initialised()
            fmu.messages.clear()
            with pytest.raises(FMICallException) as error:
                call()
            assert error.value.status == fmi3Error, function
            assert len(fmu.messages) == 1 and fmu.messages[0].startswith(f"plant: {function} is not supported"), \
                fmu.messages
        initialised()
        fmu.messages.clear()
        with pytest.raises(FMICallException):
            fmu.fmu.getFloat32([0])
        assert fmu.messages == ["plant: fmi3GetFloat32: no variable of this type has value reference 0"]
        initialised()
        fmu.messages.clear()
        with pytest.raises(FMICallException):
            fmu.fmu.updateDiscreteStates()
        assert fmu.messages == ["plant: fmi3UpdateDiscreteStates must not be called in StepMode"]
        initialised()
        assert fmu.fmu.getFloat64([fmu.vars["time"].valueReference]) == [0.0]
        fmu.fmu.doStep(0.0, 0.5)
        assert fmu.fmu.getFloat64([fmu.vars["time"].valueReference]) == [0.5]
    finally:
        fmu.fmu.freeInstance()

    messages = []
    md = read_model_description(str(fmi3_fmu_dir / "TcpaPlant.fmu"))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmi3_fmu_dir / "TcpaPlant.fmu")),
                      modelIdentifier="TcpaPlant", instanceName="events")
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(eventModeUsed=True, logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
    assert messages == ["events: fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)"]


# ---- the sources and the build command ------------------------------------------------------------------


@pytest.mark.skipif(not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")),
                    reason="rebuilds the x86_64-linux binary")
@pytest.mark.parametrize("name", NATIVE, ids=NATIVE)
def test_fmi3_sources_rebuild_the_binary_from_the_build_description(fmi3_fmu_dir, tmp_path, name):
    unzipped = Path(extract(str(fmi3_fmu_dir / f"{name}.fmu"), unzipdir=str(tmp_path / "fmu")))
    sources = unzipped / "sources"
    config = ET.parse(sources / "buildDescription.xml").getroot().find("BuildConfiguration")
    files = [str(sources / f.get("name")) for f in config.iter("SourceFile")]
    options = config.find("SourceFileSet").get("compilerOptions").split()
    libraries = [f"-l{lib.get('name')}" for lib in config.iter("Library")]
    binary = unzipped / "binaries" / "x86_64-linux" / f"{name}.so"
    binary.unlink()
    result = run_zig(["cc", "-target", "x86_64-linux-gnu", "-std=c99", "-O2", "-shared", "-fPIC", *options,
                      "-I", str(sources), "-o", str(binary), *files, *libraries])
    assert result.returncode == 0, result.stderr
    ref, _ = _reference(name)
    rebuilt = _simulate(unzipped, name)
    shipped = _simulate(fmi3_fmu_dir / f"{name}.fmu", name)
    for column in ref.dtype.names[1:]:
        np.testing.assert_array_equal(rebuilt[column], shipped[column])


def test_build_command_targets_fmi3_beside_fmi2_by_default():
    assert targets(("native", "python"), (2, 3)) == [("native", 2), ("native", 3), ("python", 2)]
    assert targets(("native", "python"), (3,)) == [("native", 3)]
    with pytest.raises(BuildOptionError, match="FMI 2.0 only"):
        targets(("python",), (3,))


def test_build_command_with_fmi_3_writes_fmus_build_fmi3(tmp_path):
    cli = Path(sys.executable).parent / "tcpa-fmi"
    result = subprocess.run([str(cli), "build", "TcpaPlant", "--fmi", "3", "--dest", str(tmp_path)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    built = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.fmu"))
    assert built == ["fmi3/TcpaPlant.fmu"]
    assert read_model_description(str(tmp_path / "fmi3" / "TcpaPlant.fmu")).fmiVersion == "3.0"
    refused = subprocess.run([str(cli), "build", "TcpaPlant", "--flavor", "python", "--fmi", "3",
                              "--dest", str(tmp_path)], capture_output=True, text=True)
    assert refused.returncode == 2 and "FMI 2.0 only" in refused.stderr
