"""Export a scenario case as an SSP 1.0 package (System Structure and Parameterization).

The package (a zip, ``.ssp``) holds

``SystemStructure.ssd``
    one ``ssd:System`` named after the scenario with one ``ssd:Component`` per
    scenario component (``source="resources/<Fmu>.fmu"``), its connectors (the
    inputs and outputs the connections use plus the recorded outputs, each with
    its ``ssc:`` type), the connections, and the start values of the case
    (:meth:`~tcpa_fmi.orchestration.master.Master.start_values`: preset, scenario, case)
    as an inline ``ssv:ParameterSet`` in the component's ``ssd:ParameterBindings``;
    ``ssd:DefaultExperiment`` carries the scenario's start and stop time and, as its
    annotation of type ``org.tcpa-fmi.experiment`` (SSP 1.0 has no communication step),
    the step, the scenario and case names and the metrics, which ``tcpa-fmi run
    PACKAGE.ssp`` reads (:mod:`tcpa_fmi.orchestration.ssp_in`);
``resources/<Fmu>.fmu``
    every FMU the scenario names, copied unchanged.

SSP 1.0 has no way to schedule parameter changes in time, so a scenario with
``[[events]]`` is rejected rather than exported into a package that would run
differently.

FMPy's SSP simulator (``fmpy.ssp.simulate_ssp``, FMPy 0.3.x) reads this package
but does not apply the SSD's parameter bindings itself: it only sets the
``parameter_set`` argument, by ``component.variable`` name, and cannot set
String variables; :func:`fmpy_parameter_set` turns the package's bindings into
that argument.
"""

from __future__ import annotations

import io
import logging
import math
import zipfile
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from fmpy import read_model_description

from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.names import check_name
from tcpa_fmi.orchestration.results import atomic_path
from tcpa_fmi.orchestration.scenario import Case, Scenario, find_case
from tcpa_fmi.orchestration.ssp_in import ANNOTATION_TYPE, TCPA_NS
from tcpa_fmi.errors import TcpaFmiError
from tcpa_fmi.fmu.reproducible import write_zip

logger = logging.getLogger(__name__)

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
SSD_NAME = "SystemStructure.ssd"
FMU_MIME = "application/x-fmu-sharedlibrary"

for _prefix, _uri in {**NS, "tcpa": TCPA_NS}.items():
    ET.register_namespace(_prefix, _uri)


class FmpySspError(TcpaFmiError, ValueError):
    """A parameter of an SSP package that FMPy's SSP simulator cannot set."""


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _format(value: Any, kind: str) -> str:
    """An SSV attribute value of type ``kind`` (xs:double, xs:int, xs:boolean, xs:string)."""
    if kind == "Real":
        number = float(value)
        if not math.isfinite(number):
            return "INF" if number > 0 else "-INF" if number < 0 else "NaN"
        return repr(number)
    if kind in ("Integer", "Enumeration"):
        return str(int(value))
    if kind == "Boolean":
        return "true" if bool(value) else "false"
    return str(value)


def _connectors(scenario: Scenario, variables: dict[str, dict[str, Any]]) -> dict[str, list[tuple[str, str, str]]]:
    """Per component: (name, kind, type) of every connected or recorded input and output."""
    signals = [(t, "input") for _, t in scenario.connections] + [(s, "output") for s, _ in scenario.connections]
    signals += [(s, "output") for s in scenario.record]
    out: dict[str, list[tuple[str, str, str]]] = {name: [] for name in scenario.components}
    for signal, kind in signals:
        component, name = signal.split(".")
        var = variables[component][name]
        if var.causality != kind:  # a recorded local variable is no connector in FMI 2.0
            continue
        entry = (name, kind, var.type)
        if entry not in out[component]:
            out[component].append(entry)
    return out


def system_structure(scenario: Scenario, case: Case, start_values: dict[str, dict[str, Any]],
                     variables: dict[str, dict[str, Any]]) -> ET.ElementTree:
    """The ``SystemStructure.ssd`` of one case.

    Parameters
    ----------
    scenario : Scenario
    case : Case
    start_values : dict
        Component -> {variable -> value} set before initialisation.
    variables : dict
        Component -> {variable name -> FMPy ModelVariable} of its FMU.
    """
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {
        "version": "1.0", "name": scenario.id,
        "description": f"{scenario.title}; case {case.name}; communication step {scenario.step_size!r} s",
        "generationTool": "tcpa-fmi export-ssp",
    })
    system = ET.SubElement(root, _q("ssd", "System"), {"name": scenario.id, "description": case.name})
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    connectors = _connectors(scenario, variables)
    for name, component in scenario.components.items():
        element = ET.SubElement(elements, _q("ssd", "Component"), {
            "name": name, "type": FMU_MIME, "source": f"resources/{component.fmu}.fmu"})
        if connectors[name]:
            table = ET.SubElement(element, _q("ssd", "Connectors"))
            for var_name, kind, var_type in connectors[name]:
                connector = ET.SubElement(table, _q("ssd", "Connector"), {"name": var_name, "kind": kind})
                ET.SubElement(connector, _q("ssc", var_type))
        values = start_values.get(name, {})
        if values:
            bindings = ET.SubElement(element, _q("ssd", "ParameterBindings"))
            binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"))
            inline = ET.SubElement(binding, _q("ssd", "ParameterValues"))
            parameter_set = ET.SubElement(inline, _q("ssv", "ParameterSet"), {"version": "1.0", "name": case.name})
            parameters = ET.SubElement(parameter_set, _q("ssv", "Parameters"))
            for var_name, value in values.items():
                var_type = variables[name][var_name].type
                parameter = ET.SubElement(parameters, _q("ssv", "Parameter"), {"name": var_name})
                ET.SubElement(parameter, _q("ssv", var_type), {"value": _format(value, var_type)})
    if scenario.connections:
        table = ET.SubElement(system, _q("ssd", "Connections"))
        for source, target in scenario.connections:
            start_element, start_connector = source.split(".")
            end_element, end_connector = target.split(".")
            ET.SubElement(table, _q("ssd", "Connection"), {
                "startElement": start_element, "startConnector": start_connector,
                "endElement": end_element, "endConnector": end_connector})
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {
        "startTime": repr(float(scenario.start_time)), "stopTime": repr(float(scenario.stop_time))})
    annotation = ET.SubElement(ET.SubElement(experiment, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                               {"type": ANNOTATION_TYPE})
    tcpa = ET.SubElement(annotation, f"{{{TCPA_NS}}}Experiment", {
        "stepSize": repr(float(scenario.step_size)), "scenario": scenario.id, "case": case.name})
    for m in scenario.metrics:
        ET.SubElement(tcpa, f"{{{TCPA_NS}}}Metric", {
            "name": m.name, "kind": m.kind, "output": m.output, "reference": m.reference,
            "windowStart": repr(float(m.window[0])), "windowStop": repr(float(m.window[1]))})
    ET.indent(root)
    return ET.ElementTree(root)


def export_ssp(scenario: Scenario, case: Case | str | None, fmu_dir: Path, path: Path) -> Path:
    """Write one case of ``scenario`` as an SSP 1.0 package at ``path`` (atomically).

    Parameters
    ----------
    scenario : Scenario
    case : Case or str or None
        The case or its name; None: the first case.
    fmu_dir : Path
        Folder holding ``<Name>.fmu`` for every FMU the scenario names.
    path : Path
        The ``.ssp`` file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ScenarioError
        If the case does not exist or the scenario has events (SSP 1.0 cannot
        express them), or the scenario does not match its FMUs.
    MissingFmuError
        If an FMU has not been built.
    """
    chosen = find_case(scenario, case)
    if scenario.events:
        raise ScenarioError(scenario.path, "events", [e.time for e in scenario.events],
                            "SSP 1.0 cannot schedule parameter changes in time; the package would not "
                            "reproduce this scenario")
    fmu_dir = Path(fmu_dir)
    with Master(scenario, fmu_dir) as master:
        start_values = master.start_values(chosen)
    variables = {}
    for name, component in scenario.components.items():
        check_name(component.fmu, scenario.path, f"components.{name}.fmu")  # names the package's resources/
        md = read_model_description(str(fmu_dir / f"{component.fmu}.fmu"))
        variables[name] = {v.name: v for v in md.modelVariables}
    tree = system_structure(scenario, chosen, start_values, variables)
    buffer = io.BytesIO()
    tree.write(buffer, encoding="UTF-8", xml_declaration=True)
    path = Path(path)
    entries = {SSD_NAME: buffer.getvalue()}
    entries |= {f"resources/{fmu}.fmu": (fmu_dir / f"{fmu}.fmu").read_bytes()
                for fmu in {c.fmu for c in scenario.components.values()}}
    with atomic_path(path) as tmp:
        write_zip(entries, tmp)  # reproducible: the same case and FMUs give the same bytes
    logger.info("wrote %s (%s, case %s)", path, scenario.id, chosen.name)
    return path


def fmpy_parameter_set(ssp_path: Path):
    """The package's parameter bindings as the ``parameter_set`` of ``fmpy.ssp.simulate_ssp``.

    FMPy's SSP simulator (0.3.x) reads the SSD's ``ParameterBindings`` but does
    not apply them; it sets only its ``parameter_set`` argument, matching
    ``component.variable`` names, after ``fmi2SetupExperiment`` and before
    initialisation.  It converts a Boolean with ``value != 0.0``, so the values
    here are Python numbers and Booleans, not the SSV strings (``"false"``
    would become true).  It cannot set String variables: a String binding
    equal to the FMU's start value is left out (the FMU starts with it
    anyway); any other raises.

    Parameters
    ----------
    ssp_path : Path
        A package written by :func:`export_ssp`.

    Returns
    -------
    fmpy.ssp.ssd.ParameterSet

    Raises
    ------
    FmpySspError
        If a String parameter differs from the FMU's start value.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    convert = {"Real": float, "Integer": int, "Boolean": lambda text: text.strip() in ("true", "1")}
    ssd = read_ssd(str(ssp_path))
    out = ParameterSet(name=ssd.name)
    with zipfile.ZipFile(ssp_path) as zf:
        for component in ssd.system.elements:
            parameters = [p for b in component.parameterBindings for s in b.parameterValues for p in s.parameters]
            if not parameters:
                continue
            md = read_model_description(io.BytesIO(zf.read(component.source)))
            starts = {v.name: v.start for v in md.modelVariables}
            for p in parameters:
                name = f"{component.name}.{p.name}"
                if p.type in convert:
                    out.parameters.append(Parameter(name=name, type=p.type, value=convert[p.type](p.value)))
                elif p.type == "String" and p.value == starts.get(p.name):
                    logger.debug("%s = %r is the FMU's start value; left to the FMU", name, p.value)
                else:
                    raise FmpySspError(f"{ssp_path}: {name} = {p.value!r} ({p.type}): FMPy's SSP simulator cannot "
                                       f"set it and the FMU starts with {starts.get(p.name)!r}")
    return out
