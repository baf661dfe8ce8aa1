"""The native flavor of an FMU: C sources and modelDescription.xml generated from the variable table.

The pythonfmu slave class of ``fmus/<Name>/<Name>.py`` is the one description
of an FMU's interface.  From it this module generates

- ``model_interface.h``: the ``Variables`` struct (one field per variable, in
  value-reference order), ``VR_<name>`` value references, ``N_STATES``,
  ``N_EVENT_INDICATORS``, ``VR_FIRST_STATE`` (where the states and their
  derivatives start), ``MODEL_IDENTIFIER`` and ``MODEL_GUID``;
- ``model_interface.c``: the variable table the runtime dispatches on
  (type, causality, tunability, offset) and the start values;
- ``modelDescription.xml`` with both ``<ModelExchange>`` and ``<CoSimulation>``:
  the same names, value references, descriptions, units, starts, causality,
  variability and output dependencies as the pythonfmu flavor, followed by the
  model-exchange states the slave declares in ``continuous_states`` and their
  derivatives ``der(<state>)`` (the pythonfmu flavor has no model exchange,
  hence no such variables).

The equations are in ``fmus/<Name>/model.c``; the FMI plumbing in
``fmus/runtime/`` (see :mod:`tcpa_fmi.fmu.native_build`).
"""

from __future__ import annotations

import re
import uuid
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any, Sequence

import tcpa_fmi
from tcpa_fmi.fmu.model_description import insert_unit_definitions
from tcpa_fmi.fmu.reproducible import generation_date_attribute
from tcpa_fmi.fmu.variables import Variable

STRING_SIZE = 256
"""Capacity of a String variable in the native flavor [bytes, including the terminating 0]."""

_C_TYPES = {"Real": "double", "Integer": "int", "Boolean": "int", "String": "char"}
_TCPA_TYPES = {"Real": "TCPA_REAL", "Integer": "TCPA_INTEGER", "Boolean": "TCPA_BOOLEAN", "String": "TCPA_STRING"}
_TCPA_CAUSALITY = {"input": "TCPA_INPUT", "output": "TCPA_OUTPUT", "parameter": "TCPA_PARAMETER", "local": "TCPA_LOCAL"}


@dataclass(frozen=True)
class NativeInterface:
    """Everything the native flavor needs to know about one FMU.

    Attributes
    ----------
    name : str
        Model identifier (the FMU source folder name).
    description : str
        Model description text.
    variables : tuple of Variable
        The slave's variable table (value reference = position).
    starts : dict
        Parameter start values of this build.
    continuous_states : tuple of Variable
        Model-exchange states, appended after ``variables``.
    event_indicators : int
        Number of ME event indicators.
    stop_time : float
        DefaultExperiment stop time [s].
    step_size : float
        DefaultExperiment step [s].
    start_time : float
        DefaultExperiment start time [s].
    model_name : str
        ``modelName`` of the description; ``""``: the model identifier ``name``.
    tool : str
        What ``generationTool`` names after the package and its version (``native``).
    switches : tuple of str
        Optional switches of the runtime the model turns on, defined in ``model_interface.h``
        (``fmus/runtime/runtime.h``): with ``MODEL_CS_ONLY`` the description has no ``ModelExchange``,
        with ``MODEL_HAS_INSTANCE_HOOKS`` it declares no FMU state.
    fixed_step : bool
        Every communication step is a whole multiple of ``step_size``: the description says
        ``canHandleVariableCommunicationStepSize="false"`` (FMI 3.0: and ``fixedInternalStepSize``).
    """

    name: str
    description: str
    variables: tuple[Variable, ...]
    starts: dict[str, Any]
    continuous_states: tuple[Variable, ...] = ()
    event_indicators: int = 0
    stop_time: float = 20.0
    step_size: float = 0.001
    start_time: float = 0.0
    model_name: str = ""
    tool: str = "native"
    switches: tuple[str, ...] = ()
    fixed_step: bool = False

    @property
    def model_exchange(self) -> bool:
        """Whether the FMU has the model-exchange interface (``MODEL_CS_ONLY`` not among the switches)."""
        return "MODEL_CS_ONLY" not in self.switches

    @property
    def has_fmu_state(self) -> bool:
        """Whether the FMU can get, set and serialize its state (``MODEL_HAS_INSTANCE_HOOKS`` not among the switches:
        the runtime then copies the state as bytes)."""
        return "MODEL_HAS_INSTANCE_HOOKS" not in self.switches

    def description_of(self, var: Variable) -> str:
        """The description of ``var`` in the model description and the C comments: with its unit in brackets."""
        return var.full_description

    @property
    def all_variables(self) -> tuple[Variable, ...]:
        """Shared variables, then the ME states, then their derivatives."""
        derivatives = tuple(
            Variable(f"der({s.name})", "local", "Real", "", f"time derivative of {s.name}"
                     + (f" [{s.unit}/s]" if s.unit else ""))
            for s in self.continuous_states
        )
        return self.variables + self.continuous_states + derivatives

    def start(self, var: Variable) -> Any:
        """Start value of a variable in this build."""
        return self.starts.get(var.name, var.start) if var.causality == "parameter" else var.start

    @property
    def guid(self) -> str:
        """A GUID that changes whenever the interface or the start values change."""
        key = repr((self.name, [(v.name, v.type, v.causality, v.tunable, self.start(v)) for v in self.all_variables]))
        return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "tcpa-fmi:" + key)) + "}"


def c_name(name: str) -> str:
    """C identifier of a variable name: ``der(x1)`` -> ``der_x1``."""
    return re.sub(r"\W", "_", name).rstrip("_")


_C_PLAIN = frozenset(map(ord, " !#$%&'()*+,-./0123456789:;<=>@ABCDEFGHIJKLMNOPQRSTUVWXYZ[]^_`"
                              "abcdefghijklmnopqrstuvwxyz{|}~"))


def c_string(text: str) -> str:
    """``text`` as a C string literal of its UTF-8 bytes, whatever it holds.

    Printable ASCII stands for itself but for ``\\``, ``"`` and ``?`` (escaped, so that no trigraph forms);
    every other byte (control characters, the bytes of non-ASCII characters) is a three-digit octal escape,
    which no following character can extend.
    """
    out = []
    for byte in text.encode("utf-8", "surrogatepass"):
        if chr(byte) in '\\"?':
            out.append("\\" + chr(byte))
        else:
            out.append(chr(byte) if byte in _C_PLAIN else f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def c_comment(text: str) -> str:
    """``text`` made safe inside a C block comment: ``*/`` and ``/*`` broken up by a space, control characters (a
    newline among them) as spaces."""
    text = re.sub(r"[\x00-\x1f\x7f]", " ", text)
    return re.sub(r"/(?=\*)", "/ ", re.sub(r"\*(?=/)", "* ", text))


def _c_literal(value: Any, type_: str) -> str:
    if type_ == "Real":
        return repr(float(value))
    if type_ in ("Integer", "Boolean"):
        return str(int(value))
    return c_string(str(value))


def interface_header(fmu: NativeInterface, feedthrough_outputs: bool = False) -> str:
    """Text of ``model_interface.h``.

    Parameters
    ----------
    fmu : NativeInterface
        The FMU's interface.
    feedthrough_outputs : bool
        ``model.c`` defines the optional hook ``model_feedthrough_outputs`` (``fmus/runtime/runtime.h``): the
        header then defines ``MODEL_FEEDTHROUGH_OUTPUTS``, and the runtime recomputes only what depends on the
        inputs when only inputs were set.  Its outputs of ``depends_on = []`` must depend on the state only.
    """
    lines = [
        f"/* Generated by tcpa_fmi.fmu.fmi2 from the variable table of {fmu.name}: do not edit. */",
        "#ifndef MODEL_INTERFACE_H",
        "#define MODEL_INTERFACE_H",
        "",
        f"#define MODEL_IDENTIFIER {fmu.name}",
        f'#define MODEL_GUID "{fmu.guid}"',
        f"#define N_STATES {len(fmu.continuous_states)}",
        f"#define N_EVENT_INDICATORS {fmu.event_indicators}",
        f"#define VR_FIRST_STATE {len(fmu.variables)} /* the N_STATES states, then their N_STATES derivatives */",
        f"#define TCPA_STRING_SIZE {STRING_SIZE}",
        *(["#define MODEL_FEEDTHROUGH_OUTPUTS /* model.c defines model_feedthrough_outputs */"]
          if feedthrough_outputs else []),
        *(f"#define {switch}" for switch in fmu.switches),
        "",
        "typedef struct {",
    ]
    for var in fmu.all_variables:
        array = "[TCPA_STRING_SIZE]" if var.type == "String" else ""
        lines.append(f"    {_C_TYPES[var.type]} {c_name(var.name)}{array}; /* {c_comment(fmu.description_of(var))} */")
    lines += ["} Variables;", "", "enum {"]
    lines += [f"    VR_{c_name(var.name)} = {vr}," for vr, var in enumerate(fmu.all_variables)]
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


def interface_source(fmu: NativeInterface) -> str:
    """Text of ``model_interface.c``: the variable table and the start values."""
    lines = [
        f"/* Generated by tcpa_fmi.fmu.fmi2 from the variable table of {fmu.name}: do not edit. */",
        "#include <stddef.h>",
        "#include <stdio.h>",
        '#include "runtime.h"',
        "",
        "const TcpaVariable TCPA_VARIABLES[] = {",
    ]
    for var in fmu.all_variables:
        tunable = int(var.causality != "parameter" or var.tunable)
        lines.append(f"    {{{c_string(var.name)}, {_TCPA_TYPES[var.type]}, {_TCPA_CAUSALITY[var.causality]}, "
                     f"{tunable}, offsetof(Variables, {c_name(var.name)})}},")
    lines += ["};", f"const int TCPA_N_VARIABLES = {len(fmu.all_variables)};", "",
              "void tcpa_set_start_values(Variables *var) {"]
    for var in fmu.all_variables:
        value = _c_literal(fmu.start(var), var.type)
        if var.type == "String":
            lines.append(f'    snprintf(var->{c_name(var.name)}, TCPA_STRING_SIZE, "%s", {value});')
        elif value.lower() in ("nan", "inf", "-inf"):
            raise ValueError(f"{fmu.name}: start value of {var.name} = {value} is not finite")
        else:
            lines.append(f"    var->{c_name(var.name)} = {value};")
    lines += ["}", ""]
    return "\n".join(lines)


def xml_start(value: Any, type_: str) -> str:
    """A start value as the model description writes it (both FMI versions)."""
    if type_ == "Real":
        return repr(float(value))
    if type_ == "Boolean":
        return "true" if value else "false"
    if type_ == "Integer":
        return str(int(value))
    return str(value)


def model_description(fmu: NativeInterface, source_files: Sequence[str]) -> bytes:
    """modelDescription.xml of the native flavor (FMI 2.0, ModelExchange unless ``MODEL_CS_ONLY``, and CoSimulation).

    Parameters
    ----------
    fmu : NativeInterface
        A variable table: an FMU of ``fmus/`` or another model of the runtime (the loop FMU).
    source_files : sequence of str
        C files of ``sources/`` (``SourceFiles``).
    """
    variables = fmu.all_variables
    index = {var.name: i + 1 for i, var in enumerate(variables)}
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": fmu.model_name or fmu.name,
        "guid": fmu.guid,
        "description": fmu.description,
        "generationTool": f"tcpa-fmi {tcpa_fmi.__version__} ({fmu.tool})",
        **generation_date_attribute(),
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": str(fmu.event_indicators),
    })
    state = str(fmu.has_fmu_state).lower()
    common = {"modelIdentifier": fmu.name, "canGetAndSetFMUstate": state, "canSerializeFMUstate": state,
              "canNotUseMemoryManagementFunctions": "true"}
    nodes = [ET.SubElement(root, "ModelExchange", {**common, "completedIntegratorStepNotNeeded": "true"})
             ] if fmu.model_exchange else []
    nodes.append(ET.SubElement(root, "CoSimulation", {
        **common, "canHandleVariableCommunicationStepSize": str(not fmu.fixed_step).lower()}))
    for node in nodes:
        files = ET.SubElement(node, "SourceFiles")
        for name in source_files:
            ET.SubElement(files, "File", {"name": name})
    categories = ET.SubElement(root, "LogCategories")
    ET.SubElement(categories, "Category", {"name": "logStatusError", "description": "Log messages with fmi2Error status."})
    ET.SubElement(categories, "Category", {"name": "logAll", "description": "Log all messages."})
    ET.SubElement(root, "DefaultExperiment", {"startTime": repr(float(fmu.start_time)),
                                              "stopTime": repr(float(fmu.stop_time)),
                                              "stepSize": repr(float(fmu.step_size))})
    model_variables = ET.SubElement(root, "ModelVariables")
    units = []
    n_shared = len(fmu.variables) + len(fmu.continuous_states)
    for vr, var in enumerate(variables):
        attrib = {"name": var.name, "valueReference": str(vr), "description": fmu.description_of(var),
                  "causality": var.causality}
        if var.causality == "parameter":
            attrib["variability"] = "tunable" if var.tunable else "fixed"
            attrib["initial"] = "exact"
        elif var.type != "Real":
            attrib["variability"] = "discrete"
        sv = ET.SubElement(model_variables, "ScalarVariable", attrib)
        typed: dict[str, str] = {}
        if var.causality in ("parameter", "input"):
            typed["start"] = xml_start(fmu.start(var), var.type)
        if var.type == "Real" and var.unit:
            typed["unit"] = var.unit
            if var.unit not in units:
                units.append(var.unit)
        if vr >= n_shared:
            typed["derivative"] = str(index[fmu.continuous_states[vr - n_shared].name])
        ET.SubElement(sv, var.type, typed)
    insert_unit_definitions(root, units)

    structure = ET.SubElement(root, "ModelStructure")
    outputs = [var for var in variables if var.causality == "output"]
    derivatives = variables[n_shared:]
    if outputs:
        node = ET.SubElement(structure, "Outputs")
        for var in outputs:
            deps = " ".join(str(index[name]) for name in (var.depends_on or ()))
            attrib = {"index": str(index[var.name]), "dependencies": deps}
            if deps:
                attrib["dependenciesKind"] = " ".join("dependent" for _ in var.depends_on)
            ET.SubElement(node, "Unknown", attrib)
    if derivatives:
        node = ET.SubElement(structure, "Derivatives")
        for var in derivatives:
            ET.SubElement(node, "Unknown", {"index": str(index[var.name])})
    initial = sorted(index[var.name] for var in outputs + list(fmu.continuous_states) + list(derivatives))
    if initial:
        node = ET.SubElement(structure, "InitialUnknowns")
        for i in initial:
            ET.SubElement(node, "Unknown", {"index": str(i)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
