"""Complete the model description pythonfmu writes.

pythonfmu writes variables, a DefaultExperiment and a bare ModelStructure.
This module adds what importers need from a self-describing FMU, taken from
the slave's variable table:

- ``UnitDefinitions`` and the ``unit`` attribute of every Real variable;
- output dependencies in ``ModelStructure/Outputs`` (``dependencies=""`` for an
  output that depends on the state only, so an importer sees no algebraic
  loop through a plant) and the matching ``InitialUnknowns``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Iterable

from tcpa_fmi.fmu.variables import Variable
from tcpa_fmi.errors import TcpaFmiError

BASE_UNITS: dict[str, dict[str, str]] = {
    "V": {"kg": "1", "m": "2", "s": "-3", "A": "-1"},
    "V2": {"kg": "2", "m": "4", "s": "-6", "A": "-2"},
    "%": {"factor": "0.01"},
    "mm": {"m": "1", "factor": "0.001"},
    "s": {"s": "1"},
    "1/s": {"s": "-1"},
    "Hz": {"s": "-1"},
    "rad": {"rad": "1"},
    "rad/s": {"rad": "1", "s": "-1"},
    "N": {"kg": "1", "m": "1", "s": "-2"},
    "N/s": {"kg": "1", "m": "1", "s": "-3"},
    "N.m": {"kg": "1", "m": "2", "s": "-2"},
    "m": {"m": "1"},
    "kg": {"kg": "1"},
    "kg.m2": {"kg": "1", "m": "2"},
    "m/s": {"m": "1", "s": "-1"},
    "K": {"K": "1"},
    "degC": {"K": "1", "offset": "273.15"},
    "ohm": {"kg": "1", "m": "2", "s": "-3", "A": "-2"},
    "1/K": {"K": "-1"},
    "J/K": {"kg": "1", "m": "2", "s": "-2", "K": "-1"},
    "W/(m2.K)": {"kg": "1", "s": "-3", "K": "-1"},
    "m2": {"m": "2"},
    "%.s": {"s": "1", "factor": "0.01"},
    "V2/%": {"kg": "2", "m": "4", "s": "-6", "A": "-2", "factor": "100"},
    "V2/(%.s)": {"kg": "2", "m": "4", "s": "-7", "A": "-2", "factor": "100"},
    "N/m": {"kg": "1", "s": "-2"},
    "N.s/m": {"kg": "1", "s": "-1"},
    "N/K": {"kg": "1", "m": "1", "s": "-2", "K": "-1"},
    "1/s2": {"s": "-2"},
    "1/s3": {"s": "-3"},
    "%/s": {"s": "-1", "factor": "0.01"},
    "%/(V2.s)": {"kg": "-2", "m": "-4", "s": "5", "A": "2", "factor": "0.01"},
    "%/(V2.s3)": {"kg": "-2", "m": "-4", "s": "3", "A": "2", "factor": "0.01"},
    "V/%": {"kg": "1", "m": "2", "s": "-3", "A": "-1", "factor": "100"},
    "V/(%.s)": {"kg": "1", "m": "2", "s": "-4", "A": "-1", "factor": "100"},
    "V.s/%": {"kg": "1", "m": "2", "s": "-2", "A": "-1", "factor": "100"},
    "V/rad": {"kg": "1", "m": "2", "s": "-3", "A": "-1", "rad": "-1"},
    "V/(rad.s)": {"kg": "1", "m": "2", "s": "-4", "A": "-1", "rad": "-1"},
    "rad.s": {"rad": "1", "s": "1"},
    "N/V2": {"kg": "-1", "m": "-3", "s": "4", "A": "2"},
    "N.m.s/rad": {"kg": "1", "m": "2", "s": "-1", "rad": "-1"},
    "m/s2": {"m": "1", "s": "-2"},
}
"""SI decomposition of every unit symbol the variable tables use."""

_ORDER_AFTER_UNITS = ("TypeDefinitions", "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables")


class UnknownUnitError(TcpaFmiError, ValueError):
    """A variable uses a unit symbol that has no SI decomposition in :data:`BASE_UNITS`."""


def complete(xml_text: bytes, variables: Iterable[Variable]) -> bytes:
    """Return the model description with units and output dependencies added.

    Parameters
    ----------
    xml_text : bytes
        modelDescription.xml as written by pythonfmu.
    variables : iterable of Variable
        The slave's variable table, in value-reference order.
    """
    table = {var.name: var for var in variables}
    root = ET.fromstring(xml_text)
    scalar_variables = root.find("ModelVariables").findall("ScalarVariable")
    index = {sv.get("name"): i + 1 for i, sv in enumerate(scalar_variables)}

    units = []
    for sv in scalar_variables:
        var = table[sv.get("name")]
        if var.unit and var.type == "Real":
            sv.find("Real").set("unit", var.unit)
            if var.unit not in units:
                units.append(var.unit)
    insert_unit_definitions(root, units)

    structure = root.find("ModelStructure")
    structure.clear()
    outputs = [var for var in table.values() if var.causality == "output"]
    if outputs:
        outputs_node = ET.SubElement(structure, "Outputs")
        initial_node = ET.SubElement(structure, "InitialUnknowns")
        for var in outputs:
            deps = " ".join(str(index[name]) for name in (var.depends_on or ()))
            attrib = {"index": str(index[var.name]), "dependencies": deps}
            if deps:
                attrib["dependenciesKind"] = " ".join("dependent" for _ in var.depends_on)
            ET.SubElement(outputs_node, "Unknown", attrib)
            ET.SubElement(initial_node, "Unknown", {"index": str(index[var.name])})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def insert_unit_definitions(root: ET.Element, units: list[str]) -> None:
    """Insert ``UnitDefinitions`` for ``units`` (symbols of :data:`BASE_UNITS`) before the first later element."""
    if not units:
        return
    node = ET.Element("UnitDefinitions")
    for unit in units:
        if unit not in BASE_UNITS:
            raise UnknownUnitError(f"unit {unit!r} has no SI decomposition in BASE_UNITS")
        unit_node = ET.SubElement(node, "Unit", {"name": unit})
        ET.SubElement(unit_node, "BaseUnit", BASE_UNITS[unit])
    children = list(root)
    position = next(i for i, child in enumerate(children) if child.tag in _ORDER_AFTER_UNITS)
    root.insert(position, node)
