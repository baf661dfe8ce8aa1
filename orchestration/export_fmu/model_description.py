"""modelDescription.xml of the loop FMU (FMI 2.0 or FMI 3.0 co-simulation), generated from the plan.

Value references: output i is i, input j is ``len(outputs) + j``; FMI 3.0 adds
the independent variable ``time`` after them.  Every output is a continuous
Real (Float64) named ``component.variable`` with the component's unit and
description; ``ModelStructure`` lists, per output, the loop inputs it depends on
directly through feedthrough (none in a closed loop).  The FMU cannot handle a
variable communication step: a step is a whole multiple of the scenario's
communication step, which is also ``DefaultExperiment/stepSize`` (and, in
FMI 3.0, ``fixedInternalStepSize``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Sequence

import tcpa_fmi
from tcpa_fmi.orchestration.plan import LoopPlan
from tcpa_fmi.fmu.model_description import insert_unit_definitions
from tcpa_fmi.fmu.reproducible import generation_date_attribute

TIME_NAME = "time"


def _description(plan: LoopPlan) -> str:
    text = f"tcpa-fmi scenario {plan.scenario}, case {plan.case}: {len(plan.components)} component FMUs " \
           f"({', '.join(c.name for c in plan.components)}) co-simulated Gauss-Seidel at {plan.step_size!r} s"
    if plan.dropped:
        text += f"; left out: {', '.join(plan.dropped)}"
    return text


def _root(plan: LoopPlan, fmi_version: int, token: str) -> ET.Element:
    attrib = {"fmiVersion": f"{fmi_version}.0", "modelName": f"{plan.scenario}_{plan.case}"}
    attrib["guid" if fmi_version == 2 else "instantiationToken"] = token
    attrib.update({
        "description": _description(plan),
        "generationTool": f"tcpa-fmi {tcpa_fmi.__version__} (export-fmu)",
        **generation_date_attribute(),
        "variableNamingConvention": "structured",
    })
    if fmi_version == 2:
        attrib["numberOfEventIndicators"] = "0"
    return ET.Element("fmiModelDescription", attrib)


def _common(root: ET.Element, plan: LoopPlan, fmi_version: int) -> None:
    categories = ET.SubElement(root, "LogCategories")
    ET.SubElement(categories, "Category", {"name": "logStatusError",
                                           "description": f"Log messages with fmi{fmi_version}Error status."})
    ET.SubElement(categories, "Category", {"name": "logAll", "description": "Log all messages."})
    ET.SubElement(root, "DefaultExperiment", {"startTime": repr(float(plan.start_time)),
                                              "stopTime": repr(float(plan.stop_time)),
                                              "stepSize": repr(float(plan.step_size))})


def _units(plan: LoopPlan, extra: Sequence[str] = ()) -> list[str]:
    units = []
    for var in list(plan.outputs) + list(plan.inputs):
        if var.unit and var.unit not in units:
            units.append(var.unit)
    return units + [u for u in extra if u not in units]


def model_description(plan: LoopPlan, fmi_version: int, token: str, identifier: str,
                      source_files: Sequence[str]) -> bytes:
    """The loop FMU's modelDescription.xml.

    Parameters
    ----------
    plan : LoopPlan
    fmi_version : {2, 3}
    token : str
        GUID (FMI 2.0) or instantiationToken (FMI 3.0), also in loop.cfg.
    identifier : str
        modelIdentifier: the binaries are ``binaries/<platform>/<identifier><suffix>``.
    source_files : sequence of str
        C files of ``sources/`` (FMI 2.0 ``SourceFiles``).
    """
    return (_fmi2 if fmi_version == 2 else _fmi3)(plan, token, identifier, source_files)


def _fmi2(plan: LoopPlan, token: str, identifier: str, source_files: Sequence[str]) -> bytes:
    root = _root(plan, 2, token)
    cs = ET.SubElement(root, "CoSimulation", {"modelIdentifier": identifier,
                                              "canHandleVariableCommunicationStepSize": "false",
                                              "canNotUseMemoryManagementFunctions": "true"})
    files = ET.SubElement(cs, "SourceFiles")
    for name in source_files:
        ET.SubElement(files, "File", {"name": name})
    _common(root, plan, 2)
    model_variables = ET.SubElement(root, "ModelVariables")
    for vr, var in enumerate(plan.outputs):
        sv = ET.SubElement(model_variables, "ScalarVariable", {
            "name": var.name, "valueReference": str(vr), "description": var.description, "causality": "output"})
        ET.SubElement(sv, "Real", {"unit": var.unit} if var.unit else {})
    for j, var in enumerate(plan.inputs):
        sv = ET.SubElement(model_variables, "ScalarVariable", {
            "name": var.name, "valueReference": str(len(plan.outputs) + j), "description": var.description,
            "causality": "input"})
        ET.SubElement(sv, "Real", {"start": repr(float(var.start or 0.0)), **({"unit": var.unit} if var.unit else {})})
    insert_unit_definitions(root, _units(plan))
    index = {var.name: i + 1 for i, var in enumerate(list(plan.outputs) + list(plan.inputs))}
    structure = ET.SubElement(root, "ModelStructure")
    if plan.outputs:
        node = ET.SubElement(structure, "Outputs")
        for var in plan.outputs:
            attrib = {"index": str(index[var.name]), "dependencies": " ".join(str(index[d]) for d in var.depends_on)}
            if var.depends_on:
                attrib["dependenciesKind"] = " ".join("dependent" for _ in var.depends_on)
            ET.SubElement(node, "Unknown", attrib)
        node = ET.SubElement(structure, "InitialUnknowns")
        for var in plan.outputs:
            ET.SubElement(node, "Unknown", {"index": str(index[var.name])})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _fmi3(plan: LoopPlan, token: str, identifier: str, source_files: Sequence[str]) -> bytes:
    del source_files  # FMI 3.0 lists them in sources/buildDescription.xml
    root = _root(plan, 3, token)
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "needsExecutionTool": "false", "canGetAndSetFMUState": "false",
        "canSerializeFMUState": "false", "canHandleVariableCommunicationStepSize": "false",
        "fixedInternalStepSize": repr(float(plan.step_size)), "hasEventMode": "false"})
    _common(root, plan, 3)
    model_variables = ET.SubElement(root, "ModelVariables")
    for vr, var in enumerate(plan.outputs):
        ET.SubElement(model_variables, "Float64", {
            "name": var.name, "valueReference": str(vr), "description": var.description, "causality": "output",
            "variability": "continuous", **({"unit": var.unit} if var.unit else {})})
    for j, var in enumerate(plan.inputs):
        ET.SubElement(model_variables, "Float64", {
            "name": var.name, "valueReference": str(len(plan.outputs) + j), "description": var.description,
            "causality": "input", "variability": "continuous", **({"unit": var.unit} if var.unit else {}),
            "start": repr(float(var.start or 0.0))})
    time_vr = len(plan.outputs) + len(plan.inputs)
    ET.SubElement(model_variables, "Float64", {"name": TIME_NAME, "valueReference": str(time_vr),
                                               "description": "simulation time [s]", "causality": "independent",
                                               "variability": "continuous", "unit": "s"})
    insert_unit_definitions(root, _units(plan, ["s"]))
    vr_of = {var.name: i for i, var in enumerate(list(plan.outputs) + list(plan.inputs))}
    structure = ET.SubElement(root, "ModelStructure")
    for var in plan.outputs:
        attrib = {"valueReference": str(vr_of[var.name]),
                  "dependencies": " ".join(str(vr_of[d]) for d in var.depends_on)}
        if var.depends_on:
            attrib["dependenciesKind"] = " ".join("dependent" for _ in var.depends_on)
        ET.SubElement(structure, "Output", attrib)
    for var in plan.outputs:
        ET.SubElement(structure, "InitialUnknown", {"valueReference": str(vr_of[var.name])})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_description(identifier: str, source_files: Sequence[str]) -> bytes:
    """``sources/buildDescription.xml`` (FMI 3.0): the C files an importer compiles to rebuild the loop."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {
        "modelIdentifier": identifier,
        "description": "plain C99; loads the component FMUs of resources/ with dlopen (libdl) or LoadLibrary"})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99", "compilerOptions": "-ffp-contract=off"})
    for name in source_files:
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(files, "IncludeDirectory", {"name": "."})
    for name, what in (("m", "C math library"), ("dl", "dynamic loading (POSIX)")):
        ET.SubElement(config, "Library", {"name": name, "external": "true", "description": what})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
