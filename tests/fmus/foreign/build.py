"""Build ForeignPlant, an FMU written as a stranger would write one, for the tests of foreign FMUs.

ForeignPlant (``plant.c`` + ``fmi2_plant.c`` or ``fmi3_plant.c``, plain C on the FMI headers FMPy ships) is
the Hammerstein plant of preset ``ch3_2`` under names of its own::

    position = G(s)[voltage^2],   G(s) = gain / (s^3 + c2 s^2 + c1 s + c0)      [%], voltage in [V]

realised in observable canonical form (states ``position``, ``s2``, ``s3``), stepped exactly for a voltage held
over the step in co-simulation (the top rows of ``e^([A B; 0 0] h)``), integrated by the importer in model
exchange.  One event indicator, ``contact_gap = position - contact_limit`` (default 20 %, the coil-contact
limit of the lab actuator, above the 11.3 % that 10 V can reach), drives the Boolean output ``contact``; with
``halt_on_contact`` the FMU ends the simulation at the first contact (as Reference-FMUs' Stair ends at 9 s).

Its model descriptions are written here by hand, not by tcpa-fmi's generator; only the compiler comes from
the project (:func:`tcpa_fmi.fmu.native_build.zig_cc`).  FMI 2.0 and FMI 3.0, model exchange and co-simulation
in one binary each.
"""

from __future__ import annotations

import platform
import sys
import tempfile
import zipfile
from pathlib import Path

from tcpa_fmi.fmu.native_build import CompilerError, fmi2_headers_dir, zig_cc

HERE = Path(__file__).resolve().parent
MODEL = "ForeignPlant"
SOURCES = {2: ("plant.c", "fmi2_plant.c"), 3: ("plant.c", "fmi3_plant.c")}
FLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-Wall", "-ffp-contract=off", "-g0")

GAIN, C0, C1, C2 = 94.44, 836.9, 2269.0, 92.5
"""ForeignPlant's start values: G(s) = 94.44 / (s^3 + 92.5 s^2 + 2269 s + 836.9), the thesis's ch3_2 fit."""
CONTACT_LIMIT = 20.0
"""Start value of ``contact_limit`` [%]."""

GUID = "{5f1c1a52-0b6e-4f0e-9d38-7a1f0c2b9e41}"
TOKEN = "{9a3e07c4-6c2d-4b1f-8e55-2f0d7b6a1c93}"

# (FMI platform folder, zig target, suffix) per FMI version
TARGETS = {
    2: {"linux64": ("x86_64-linux-gnu", ".so"), "win64": ("x86_64-windows-gnu", ".dll"),
        "darwin64": ("x86_64-macos", ".dylib")},
    3: {"x86_64-linux": ("x86_64-linux-gnu", ".so"), "x86_64-windows": ("x86_64-windows-gnu", ".dll"),
        "x86_64-darwin": ("x86_64-macos", ".dylib"), "aarch64-darwin": ("aarch64-macos", ".dylib")},
}


def host_platform(fmi_version: int) -> str:
    """The FMI ``fmi_version`` platform folder of this machine (``linux64``, ``x86_64-linux``, ...)."""
    machine = platform.machine().lower()
    arch = "aarch64" if machine in ("arm64", "aarch64") else "x86_64"
    system = {"linux": "linux", "win32": "windows", "darwin": "darwin"}[sys.platform]
    if fmi_version == 2:
        return {"linux": "linux64", "windows": "win64", "darwin": "darwin64"}[system]
    return f"{arch}-{system}"


UNITS = """    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="V2"><BaseUnit kg="2" m="4" s="-6" A="-2"/></Unit>
    <Unit name="%"/>
"""

FMI2_DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{MODEL}" guid="{GUID}"
  description="Heated coil actuator: position = gain/(s^3 + c2 s^2 + c1 s + c0) [voltage^2], with a contact limit"
  generationTool="written by hand for the tcpa-fmi tests" variableNamingConvention="structured"
  numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="{MODEL}"/>
  <CoSimulation modelIdentifier="{MODEL}" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
{UNITS}  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="@stop_time@" stepSize="@step_size@"/>
  <ModelVariables>
    <ScalarVariable name="voltage" valueReference="1" causality="input" variability="continuous"
      description="voltage across the coil"><Real start="0.0" unit="V"/></ScalarVariable>
    <ScalarVariable name="position" valueReference="2" causality="output" variability="continuous" initial="exact"
      description="contraction of the 100 mm coil"><Real start="0" unit="%"/></ScalarVariable>
    <ScalarVariable name="contact" valueReference="3" causality="output" variability="discrete" initial="calculated"
      description="position above contact_limit"><Boolean/></ScalarVariable>
    <ScalarVariable name="power" valueReference="15" causality="output" variability="continuous"
      initial="calculated" description="voltage^2"><Real unit="V2"/></ScalarVariable>
    <ScalarVariable name="gain" valueReference="4" causality="parameter" variability="fixed" initial="exact">
      <Real start="{GAIN!r}"/></ScalarVariable>
    <ScalarVariable name="c0" valueReference="5" causality="parameter" variability="fixed" initial="exact">
      <Real start="{C0!r}"/></ScalarVariable>
    <ScalarVariable name="c1" valueReference="6" causality="parameter" variability="fixed" initial="exact">
      <Real start="{C1!r}"/></ScalarVariable>
    <ScalarVariable name="c2" valueReference="7" causality="parameter" variability="fixed" initial="exact">
      <Real start="{C2!r}"/></ScalarVariable>
    <ScalarVariable name="contact_limit" valueReference="8" causality="parameter" variability="fixed"
      initial="exact"><Real start="@contact_limit@" unit="%"/></ScalarVariable>
    <ScalarVariable name="halt_on_contact" valueReference="9" causality="parameter" variability="fixed"
      initial="exact" description="end the simulation at the first contact"><Boolean start="@halt@"/></ScalarVariable>
    <ScalarVariable name="s2" valueReference="10" causality="local" variability="continuous" initial="exact">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="s3" valueReference="11" causality="local" variability="continuous" initial="exact">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(position)" valueReference="12" causality="local" variability="continuous"
      initial="calculated"><Real derivative="2" unit="%"/></ScalarVariable>
    <ScalarVariable name="der(s2)" valueReference="13" causality="local" variability="continuous"
      initial="calculated"><Real derivative="11"/></ScalarVariable>
    <ScalarVariable name="der(s3)" valueReference="14" causality="local" variability="continuous"
      initial="calculated"><Real derivative="12"/></ScalarVariable>
    <ScalarVariable name="contact_gap" valueReference="16" causality="local" variability="continuous"
      initial="calculated" description="the event indicator, position - contact_limit"><Real unit="%"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="2"/>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="4" dependencies="1"/>
    </Outputs>
    <Derivatives>
      <Unknown index="13" dependencies="2 11"/>
      <Unknown index="14" dependencies="2 12"/>
      <Unknown index="15" dependencies="1 2"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""

FMI3_DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{MODEL}" instantiationToken="{TOKEN}"
  description="Heated coil actuator: position = gain/(s^3 + c2 s^2 + c1 s + c0) [voltage^2], with a contact limit"
  generationTool="written by hand for the tcpa-fmi tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="{MODEL}"/>
  <CoSimulation modelIdentifier="{MODEL}" canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>
  <UnitDefinitions>
{UNITS}  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="@stop_time@" stepSize="@step_size@"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="voltage" valueReference="1" causality="input" start="0.0" unit="V"
      description="voltage across the coil"/>
    <Float64 name="position" valueReference="2" causality="output" variability="continuous" initial="exact"
      start="0" unit="%" description="contraction of the 100 mm coil"/>
    <Boolean name="contact" valueReference="3" causality="output" variability="discrete" initial="calculated"
      description="position above contact_limit"/>
    <Float64 name="gain" valueReference="4" causality="parameter" variability="fixed" start="{GAIN!r}"/>
    <Float64 name="c0" valueReference="5" causality="parameter" variability="fixed" start="{C0!r}"/>
    <Float64 name="c1" valueReference="6" causality="parameter" variability="fixed" start="{C1!r}"/>
    <Float64 name="c2" valueReference="7" causality="parameter" variability="fixed" start="{C2!r}"/>
    <Float64 name="contact_limit" valueReference="8" causality="parameter" variability="fixed"
      start="@contact_limit@" unit="%"/>
    <Boolean name="halt_on_contact" valueReference="9" causality="parameter" variability="fixed" start="@halt@"
      description="end the simulation at the first contact"/>
    <Float64 name="s2" valueReference="10" variability="continuous" initial="exact" start="0"/>
    <Float64 name="s3" valueReference="11" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(position)" valueReference="12" variability="continuous" derivative="2" unit="%"/>
    <Float64 name="der(s2)" valueReference="13" variability="continuous" derivative="10"/>
    <Float64 name="der(s3)" valueReference="14" variability="continuous" derivative="11"/>
    <Float64 name="power" valueReference="15" causality="output" variability="continuous" unit="V2"
      description="voltage^2"/>
    <Float64 name="contact_gap" valueReference="16" variability="continuous" unit="%"
      description="the event indicator, position - contact_limit"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="2"/>
    <Output valueReference="3" dependencies="2"/>
    <Output valueReference="15" dependencies="1"/>
    <ContinuousStateDerivative valueReference="12" dependencies="2 10"/>
    <ContinuousStateDerivative valueReference="13" dependencies="2 11"/>
    <ContinuousStateDerivative valueReference="14" dependencies="1 2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <EventIndicator valueReference="16" dependencies="2"/>
  </ModelStructure>
</fmiModelDescription>
"""


def model_description(fmi_version: int, stop_time: float = 5.0, step_size: float = 0.001,
                      contact_limit: float = CONTACT_LIMIT, halt_on_contact: bool = False) -> str:
    """ForeignPlant's modelDescription.xml for FMI ``fmi_version`` (2 or 3) with these start values.

    Parameters
    ----------
    stop_time, step_size : float
        The DefaultExperiment's stop time and step [s].
    contact_limit : float
        Start value of ``contact_limit`` [%].
    halt_on_contact : bool
        Start value of ``halt_on_contact``.
    """
    text = {2: FMI2_DESCRIPTION, 3: FMI3_DESCRIPTION}[fmi_version]
    values = {"stop_time": repr(float(stop_time)), "step_size": repr(float(step_size)), "contact_limit": repr(float(contact_limit)), "halt": "true" if halt_on_contact else "false"}
    for key, value in values.items():
        text = text.replace(f"@{key}@", value)
    return text


def compile_binary(fmi_version: int, folder: str, out: Path, contact_limit: float = CONTACT_LIMIT,
                   halt_on_contact: bool = False, crash_after: float | None = None,
                   refuse_reset: bool = False) -> Path:
    """Compile ForeignPlant for the platform ``folder`` (e.g. ``linux64``) into ``out/<folder>/``, with these
    start values of ``contact_limit`` [%] and ``halt_on_contact``; with ``crash_after`` [s] (FMI 2.0 only) its
    ``fmi2DoStep`` writes through a null pointer from that time on (an FMU that crashes its importer); with
    ``refuse_reset`` (FMI 2.0 only) its ``fmi2Reset`` returns fmi2Error with a logged message, as FMUs that
    do not implement reset do."""
    target, suffix = TARGETS[fmi_version][folder]
    binary = out / folder / f"{MODEL}{suffix}"
    binary.parent.mkdir(parents=True, exist_ok=True)
    extra = ["-lm"] if suffix == ".so" else (["-s"] if suffix == ".dll" else [])
    starts = [f"-DFOREIGN_CONTACT_LIMIT={float(contact_limit)!r}", f"-DFOREIGN_HALT_ON_CONTACT={int(halt_on_contact)}"]
    if crash_after is not None:
        starts.append(f"-DFOREIGN_CRASH_AFTER={float(crash_after)!r}")
    if refuse_reset:
        starts.append("-DFOREIGN_REFUSE_RESET")
    result = zig_cc(target, [*FLAGS, *starts, "-I", str(fmi2_headers_dir()), "-I", str(HERE), "-o", str(binary.resolve()),
                             *(str(HERE / name) for name in SOURCES[fmi_version]), *extra])
    if result.returncode != 0:
        raise CompilerError(f"zig cc -target {target} failed for {MODEL}:\n{result.stderr.strip()}")
    for leftover in binary.parent.iterdir():
        if leftover != binary:  # import library and debug files of the Windows target
            leftover.unlink()
    return binary


def build_foreign_fmu(dest: Path, fmi_version: int, platforms: tuple[str, ...] | None = None,
                      name: str = MODEL, stop_time: float = 5.0, step_size: float = 0.001,
                      contact_limit: float = CONTACT_LIMIT, halt_on_contact: bool = False,
                      crash_after: float | None = None, refuse_reset: bool = False) -> Path:
    """Build ``dest/<name>.fmu``: ForeignPlant for FMI ``fmi_version`` (2 or 3), ME and CS in one binary.

    Parameters
    ----------
    dest : Path
        Folder of the FMU (created).
    fmi_version : int
        2 or 3.
    platforms : tuple of str, optional
        FMI platform folders to compile for (keys of :data:`TARGETS`); default: this machine's only.
    name : str
        File name of the FMU without ``.fmu`` (the model identifier stays ``ForeignPlant``).
    stop_time, step_size : float
        The DefaultExperiment's stop time and step [s].
    contact_limit : float
        Start value of ``contact_limit`` [%] (compiled in and declared).
    halt_on_contact : bool
        Start value of ``halt_on_contact`` (compiled in and declared).
    crash_after : float, optional
        A test build that crashes in ``fmi2DoStep`` from this time [s] on (see :func:`compile_binary`).
    refuse_reset : bool
        A test build whose ``fmi2Reset`` fails (see :func:`compile_binary`).

    Returns
    -------
    Path
        The FMU.
    """
    dest.mkdir(parents=True, exist_ok=True)
    platforms = platforms or (host_platform(fmi_version),)
    target = dest / f"{name}.fmu"
    with tempfile.TemporaryDirectory() as tmp:
        binaries = Path(tmp) / "binaries"
        description = model_description(fmi_version, stop_time, step_size, contact_limit, halt_on_contact)
        entries = {"modelDescription.xml": description.encode("utf-8")}
        for folder in platforms:
            binary = compile_binary(fmi_version, folder, binaries, contact_limit, halt_on_contact, crash_after,
                                    refuse_reset)
            entries[f"binaries/{folder}/{binary.name}"] = binary.read_bytes()
        for source in SOURCES[fmi_version] + ("plant.h",):
            entries[f"sources/{source}"] = (HERE / source).read_bytes()
        write_fmu(target, entries)
    return target


def write_fmu(target: Path, entries: dict[str, bytes]) -> Path:
    """Zip ``entries`` (archive name to bytes) into ``target``, written as is: no name is checked."""
    partial = target.with_name(target.name + ".partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        for entry, data in entries.items():
            zf.writestr(entry, data)
    partial.replace(target)
    return target


def fmu_entries(fmu: Path) -> dict[str, bytes]:
    """The entries of the zip ``fmu``, archive name to bytes (to make altered copies in the tests)."""
    with zipfile.ZipFile(fmu) as zf:
        return {info.filename: zf.read(info) for info in zf.infolist()}
