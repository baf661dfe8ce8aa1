"""The FMI 3.0 face of the native flavor: modelDescription.xml and buildDescription.xml.

Generated from the same :class:`~tcpa_fmi.fmu.fmi2.NativeInterface` as the
FMI 2.0 description (:func:`tcpa_fmi.fmu.fmi2.model_description`), for the
same C sources compiled with ``fmus/runtime/fmi3_runtime.c``:

- both ``<ModelExchange>`` and ``<CoSimulation>`` (``canGetAndSetFMUState``,
  ``canSerializeFMUState``, ``needsExecutionTool="false"``), the GUID of the
  FMI 2.0 flavor as ``instantiationToken``;
- Real -> ``Float64``, Integer -> ``Int32``, Boolean, String, with the same
  names, value references, descriptions, units, start values, causality and
  variability;
- ``ModelStructure``: ``Output`` (with the direct input dependencies, by value
  reference), ``ContinuousStateDerivative``, ``InitialUnknown`` and
  ``EventIndicator``.

FMI 3.0 asks for two kinds of variables the variable table does not have; they
follow it, so every shared value reference stays what it is in FMI 2.0:

- the independent variable ``time`` (value reference ``len(all_variables)``);
- one local ``Float64`` ``z<i>`` per event indicator (value references
  ``len(all_variables) + i``, i = 1..N), which ``<EventIndicator>`` elements
  refer to (FMI 3.0 counts the event indicators by these elements).

The runtime serves both from outside the table (see ``fmi3_runtime.c``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Sequence

import tcpa_fmi
from tcpa_fmi.fmu.model_description import insert_unit_definitions
from tcpa_fmi.fmu.reproducible import generation_date_attribute
from tcpa_fmi.fmu.fmi2 import NativeInterface, xml_start
from tcpa_fmi.fmu.variables import Variable
from tcpa_fmi.errors import TcpaFmiError

FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
"""FMI 3.0 element of each variable-table type."""

TIME_NAME = "time"


class Fmi3NameClashError(TcpaFmiError, ValueError):
    """A variable of the table has the name of a variable the FMI 3.0 description adds (time, z<i>)."""


def time_value_reference(fmu: NativeInterface) -> int:
    """Value reference of the independent variable ``time``: the first after the variable table."""
    return len(fmu.all_variables)


def event_indicator_names(fmu: NativeInterface) -> list[str]:
    """Names of the event-indicator variables, ``z1`` .. ``zN``."""
    return [f"z{i + 1}" for i in range(fmu.event_indicators)]


def _variable_element(parent: ET.Element, fmu: NativeInterface, vr: int, var: Variable,
                      derivative_of: int | None) -> ET.Element:
    attrib = {"name": var.name, "valueReference": str(vr), "description": fmu.description_of(var),
              "causality": var.causality}
    if var.causality == "parameter":
        attrib["variability"] = "tunable" if var.tunable else "fixed"
        attrib["initial"] = "exact"
    elif var.type != "Real":
        attrib["variability"] = "discrete"
    if var.type == "Real" and var.unit:
        attrib["unit"] = var.unit
    if derivative_of is not None:
        attrib["derivative"] = str(derivative_of)
    has_start = var.causality in ("parameter", "input")
    if has_start and var.type != "String":
        attrib["start"] = xml_start(fmu.start(var), var.type)
    node = ET.SubElement(parent, FMI3_TYPES[var.type], attrib)
    if has_start and var.type == "String":
        ET.SubElement(node, "Start", {"value": xml_start(fmu.start(var), var.type)})
    return node


def model_description(fmu: NativeInterface) -> bytes:
    """modelDescription.xml of the native flavor's FMI 3.0 build (ModelExchange unless ``MODEL_CS_ONLY``, and
    CoSimulation) of a variable table: an FMU of ``fmus/`` or another model of the runtime (the loop FMU)."""
    variables = fmu.all_variables
    names = {var.name for var in variables}
    extra = [TIME_NAME, *event_indicator_names(fmu)]
    clashes = sorted(names.intersection(extra))
    if clashes:
        raise Fmi3NameClashError(f"{fmu.name}: variable {', '.join(clashes)} clashes with the FMI 3.0 "
                                 f"independent variable or event indicators (time, z1..zN)")
    vr_of = {var.name: vr for vr, var in enumerate(variables)}
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": fmu.model_name or fmu.name,
        "instantiationToken": fmu.guid,
        "description": fmu.description,
        "generationTool": f"tcpa-fmi {tcpa_fmi.__version__} ({fmu.tool}, FMI 3.0)",
        **generation_date_attribute(),
        "variableNamingConvention": "structured",
    })
    state = str(fmu.has_fmu_state).lower()
    common = {"modelIdentifier": fmu.name, "needsExecutionTool": "false", "canGetAndSetFMUState": state,
              "canSerializeFMUState": state}
    if fmu.model_exchange:
        ET.SubElement(root, "ModelExchange", {**common, "needsCompletedIntegratorStep": "false"})
    step = {"canHandleVariableCommunicationStepSize": str(not fmu.fixed_step).lower(),
            **({"fixedInternalStepSize": repr(float(fmu.step_size))} if fmu.fixed_step else {})}
    ET.SubElement(root, "CoSimulation", {**common, **step, "hasEventMode": "false"})
    categories = ET.SubElement(root, "LogCategories")
    ET.SubElement(categories, "Category", {"name": "logStatusError", "description": "Log messages with fmi3Error status."})
    ET.SubElement(categories, "Category", {"name": "logAll", "description": "Log all messages."})
    ET.SubElement(root, "DefaultExperiment", {"startTime": repr(float(fmu.start_time)),
                                              "stopTime": repr(float(fmu.stop_time)),
                                              "stepSize": repr(float(fmu.step_size))})

    model_variables = ET.SubElement(root, "ModelVariables")
    n_shared = len(fmu.variables) + len(fmu.continuous_states)
    units = []
    for vr, var in enumerate(variables):
        state = vr_of[fmu.continuous_states[vr - n_shared].name] if vr >= n_shared else None
        _variable_element(model_variables, fmu, vr, var, state)
        if var.type == "Real" and var.unit and var.unit not in units:
            units.append(var.unit)
    time_vr = time_value_reference(fmu)
    ET.SubElement(model_variables, "Float64", {"name": TIME_NAME, "valueReference": str(time_vr),
                                               "description": "simulation time [s]", "causality": "independent",
                                               "variability": "continuous", "unit": "s"})
    if "s" not in units:
        units.append("s")
    indicators = []
    for i, name in enumerate(event_indicator_names(fmu)):
        vr = time_vr + 1 + i
        indicators.append(vr)
        ET.SubElement(model_variables, "Float64", {
            "name": name, "valueReference": str(vr), "causality": "local", "variability": "continuous",
            "description": f"event indicator {i + 1} (model exchange): a state event where it changes sign"})
    insert_unit_definitions(root, units)

    structure = ET.SubElement(root, "ModelStructure")
    outputs = [var for var in variables if var.causality == "output"]
    for var in outputs:
        deps = [str(vr_of[name]) for name in (var.depends_on or ())]
        attrib = {"valueReference": str(vr_of[var.name]), "dependencies": " ".join(deps)}
        if deps:
            attrib["dependenciesKind"] = " ".join("dependent" for _ in deps)
        ET.SubElement(structure, "Output", attrib)
    derivatives = variables[n_shared:]
    for var in derivatives:
        ET.SubElement(structure, "ContinuousStateDerivative", {"valueReference": str(vr_of[var.name])})
    for vr in sorted(vr_of[var.name] for var in outputs + list(fmu.continuous_states) + list(derivatives)):
        ET.SubElement(structure, "InitialUnknown", {"valueReference": str(vr)})
    for vr in indicators:
        ET.SubElement(structure, "EventIndicator", {"valueReference": str(vr)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


LIBRARIES = {"m": "C math library (where it is separate from libc)",
             "dl": "dynamic loading (POSIX: dlopen; LoadLibrary on Windows)"}
"""The external libraries a build description may name, with their descriptions."""


def build_description(fmu: NativeInterface, source_files: Sequence[str], libraries: Sequence[str] = ()) -> bytes:
    """``sources/buildDescription.xml``: the C files an importer compiles to rebuild the FMU.

    Parameters
    ----------
    fmu : NativeInterface
    source_files : sequence of str
        C files, relative to ``sources/`` (headers are found there too).
    libraries : sequence of str
        External libraries to link, names of :data:`LIBRARIES` (``m``, ``dl``).
    """
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {
        "modelIdentifier": fmu.name,
        "description": "plain C99; -ffp-contract=off keeps the roundings of the distributed binaries"})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99", "compilerOptions": "-ffp-contract=off"})
    for name in source_files:
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(files, "IncludeDirectory", {"name": "."})
    for name in libraries:
        ET.SubElement(config, "Library", {"name": name, "external": "true", "description": LIBRARIES[name]})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
