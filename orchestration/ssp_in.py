"""Read an SSP 1.0 package (System Structure and Parameterization) as a scenario of one case.

:func:`open_ssp` unpacks the package (:func:`~tcpa_fmi.orchestration.fmu_check.safe_extract`: absolute,
``..`` and link entries refused) into a private temporary folder and reads its ``SystemStructure.ssd``
by the namespaces and element names of SSP 1.0, schema-checked with the XSD files FMPy ships
(``fmpy/ssp/schema``):

- every ``ssd:Component`` of type ``application/x-fmu-sharedlibrary`` (the default) becomes a component;
  a component of a nested ``ssd:System`` is named by its path below the top system joined with ``_``
  (``Sub_plant``): nested systems are flattened, connections through a system's connectors followed to
  the components at both ends;
- ``ssd:Connection`` becomes a connection; one with a transformation is refused (a scenario has none);
- every ``ssd:ParameterBinding`` of a component or system applies, in document order (a later value
  wins): its inline ``ssv:ParameterSet`` or its ``source`` ``.ssv`` file, its ``prefix`` prepended to the
  names, renamed and transformed by its ``ssd:ParameterMapping`` (inline or a ``.ssm`` file;
  linear, Boolean and Integer transformations).  A system's binding names its parameters
  ``element.variable`` relative to the system.  With ``parameter_set=NAME``, on each element (component
  or system) that has a parameter set named ``NAME`` only its bindings of that set apply (the
  alternatives of one element), elsewhere all;
- ``ssd:DefaultExperiment`` gives the start and stop time.  SSP 1.0 has no communication step: it is
  the ``step_size`` argument, else the annotation ``export-ssp`` writes (:data:`ANNOTATION_TYPE`), else
  the package is refused;
- every output connector of a component is recorded; the metrics are those of the annotation (a
  package ``export-ssp`` wrote), none otherwise.

A malformed package raises :class:`SspError` naming the package, the entry in the archive and the
element (its XPath); every name that becomes part of a path (the system's name, the case, the FMU and
parameter files) passes :func:`~tcpa_fmi.orchestration.names.check_name`.
"""

from __future__ import annotations

import filecmp
import logging
import math
import shutil
import tempfile
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterator

from tcpa_fmi.errors import TcpaFmiError
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.names import check_name
from tcpa_fmi.orchestration.scenario import Case, MetricSpec, Scenario, parse_scenario

logger = logging.getLogger(__name__)

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
}
SSD_NAME = "SystemStructure.ssd"
FMU_MIME = "application/x-fmu-sharedlibrary"
ANNOTATION_TYPE = "org.tcpa-fmi.experiment"
"""``ssc:Annotation`` type of the ``ssd:DefaultExperiment`` that ``export-ssp`` writes."""
TCPA_NS = "https://github.com/tcpa-fmi/ssp/experiment/1.0"
"""Namespace of the annotation's ``Experiment`` (step size, case) and ``Metric`` elements."""
SEPARATOR = "_"
"""Joins the path of a nested component below the top system into its flat name."""
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


class SspError(TcpaFmiError, ValueError):
    """A malformed or unsupported SSP package; the message names the package, the entry and the element."""

    def __init__(self, package: Path | str, entry: str, element: str, reason: str):
        self.package, self.entry, self.element, self.reason = package, entry, element, reason
        super().__init__(f"{package}: {entry}: {element}: {reason}")


@dataclass(frozen=True)
class SspSystem:
    """An SSP package read as a scenario of one case.

    Attributes
    ----------
    scenario : Scenario
        Its components (an FMU file of the unpacked package, or one of this project's FMUs by name in
        ``folder``), connections, recorded outputs, start and stop time [s],
        communication step [s], and metrics (only for a package ``export-ssp`` wrote).
    case : Case
        The one case: its name (the annotation's case, else the chosen parameter set's, else ``nominal``).
    folder : Path
        The folder of the components named by their FMU's name (this project's own FMUs, :func:`_own_name`),
        in the private temporary folder the package is unpacked in (removed when :func:`open_ssp` exits).
    parameter_sets : tuple of str
        The names of the package's parameter sets, in document order.
    exported : bool
        True if ``export-ssp`` wrote the package (it carries the annotation).
    """

    scenario: Scenario
    case: Case
    folder: Path
    parameter_sets: tuple[str, ...]
    exported: bool


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _xpath(element) -> str:
    """The element's path in its document, with the usual prefixes (``/ssd:SystemStructureDescription/...``)."""
    path = element.getroottree().getpath(element)
    for prefix, uri in NS.items():
        path = path.replace(f"{{{uri}}}", f"{prefix}:")
    return path


class _Reader:
    """Reads one package unpacked in ``folder``; errors name ``package``."""

    def __init__(self, package: Path, folder: Path, parameter_set: str | None):
        self.package, self.folder, self.parameter_set = package, folder, parameter_set
        self.components: dict[tuple[str, ...], dict[str, Any]] = {}
        """Path below the top system -> {element, entry, source, connectors, values}."""
        self.systems: set[tuple[str, ...]] = set()
        self.edges: list[tuple[tuple, tuple, Any]] = []
        """(start key, end key, element) with key = (element path, connector)."""
        self.set_names: list[str] = []
        self.applied: list[str] = []

    def error(self, entry: str, element, reason: str) -> SspError:
        return SspError(self.package, entry, element if isinstance(element, str) else _xpath(element), reason)

    # -- files --------------------------------------------------------------------

    def entry_path(self, uri: str, entry: str, element, what: str) -> tuple[str, Path]:
        """The archive entry a ``source`` URI names (relative to the package root) and its unpacked file."""
        if not uri or "://" in uri or uri.startswith("/"):
            raise self.error(entry, element, f"source = {uri!r}: {what} must be a relative path inside the package")
        parts = [p for p in uri.split("/") if p not in ("", ".")]
        for part in parts:
            try:
                check_name(part, f"{self.package}: {entry}: {_xpath(element)}", "source")
            except ScenarioError as exc:
                raise self.error(entry, element, f"source = {uri!r}: {exc.reason}") from None
        name = "/".join(parts)
        path = self.folder.joinpath(*parts)
        if not path.is_file():
            raise self.error(entry, element, f"source = {uri!r}: no such entry in the package")
        return name, path

    def parse(self, entry: str, path: Path, schema: str, root_tag: str):
        """Parse an XML entry and check it against FMPy's copy of the SSP 1.0 schema ``schema``."""
        from lxml import etree

        import fmpy.ssp.ssd

        try:
            tree = etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True))
        except etree.XMLSyntaxError as exc:
            raise self.error(entry, f"line {exc.lineno}", f"not well-formed XML: {exc.msg}") from None
        root = tree.getroot()
        if root.tag != root_tag:
            raise self.error(entry, root.tag, f"the root element must be {root_tag}")
        xsd = Path(fmpy.ssp.ssd.__file__).parent / "schema" / schema
        checker = etree.XMLSchema(file=str(xsd))
        if not checker.validate(tree):
            first = checker.error_log[0]
            where = first.path
            for prefix, uri in NS.items():
                where = where.replace(f"{{{uri}}}", f"{prefix}:")
            raise self.error(entry, f"{where} (line {first.line})", f"not valid SSP 1.0 ({schema}): {first.message}")
        return root

    # -- structure ----------------------------------------------------------------

    def system(self, element, path: tuple[str, ...]) -> None:
        self.systems.add(path)
        for connection in element.iterfind("ssd:Connections/ssd:Connection", NS):
            if len(connection):
                raise self.error(SSD_NAME, connection, "a connection with a transformation is not supported "
                                                       "(the scenario's connections copy values)")
            start = (path + ((connection.get("startElement"),) if connection.get("startElement") else ()),
                     connection.get("startConnector"))
            end = (path + ((connection.get("endElement"),) if connection.get("endElement") else ()),
                   connection.get("endConnector"))
            self.edges.append((start, end, connection))
        elements = element.find(_q("ssd", "Elements"))
        children = list(elements) if elements is not None else []
        names = [c.get("name") for c in children]
        for child in children:
            if names.count(child.get("name")) > 1:
                raise self.error(SSD_NAME, child, f"name = {child.get('name')!r}: two elements of one system "
                                                  "have this name")
            if child.tag == _q("ssd", "Component"):
                self.component(child, path + (child.get("name"),))
            elif child.tag == _q("ssd", "System"):
                self.system(child, path + (child.get("name"),))
            elif child.tag == _q("ssd", "SignalDictionaryReference"):
                raise self.error(SSD_NAME, child, "signal dictionaries are not supported")
        self.bindings(element, path)

    def component(self, element, path: tuple[str, ...]) -> None:
        kind = element.get("type", FMU_MIME)
        if kind != FMU_MIME:
            raise self.error(SSD_NAME, element, f"type = {kind!r}: only FMU components ({FMU_MIME}) can be run")
        if element.get("implementation", "Any") not in ("Any", "CoSimulation"):
            raise self.error(SSD_NAME, element, f"implementation = {element.get('implementation')!r}: "
                                                "only co-simulation is supported")
        entry, file = self.entry_path(element.get("source"), SSD_NAME, element, "an FMU")
        connectors = [(c.get("name"), c.get("kind"))
                      for c in element.iterfind("ssd:Connectors/ssd:Connector", NS)]
        self.components[path] = {"element": element, "entry": entry, "file": file, "connectors": connectors,
                                 "values": {}}
        self.bindings(element, path)

    # -- parameters ---------------------------------------------------------------

    def bindings(self, element, path: tuple[str, ...]) -> None:
        """Apply the element's bindings in document order; those of the chosen parameter set only, where the
        element has one of that name."""
        chosen = []
        for binding in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            sets = []
            if binding.get("source") is not None:
                if binding.get("sourceBase", "SSD") != "SSD":
                    raise self.error(SSD_NAME, binding, "sourceBase = 'component' is not supported")
                entry, file = self.entry_path(binding.get("source"), SSD_NAME, binding, "a parameter file")
                sets.append((entry, self.parse(entry, file, "SystemStructureParameterValues.xsd",
                                               _q("ssv", "ParameterSet"))))
            sets += [(SSD_NAME, s) for s in binding.iterfind("ssd:ParameterValues/ssv:ParameterSet", NS)]
            mapping = self.mapping(binding)
            for entry, parameter_set in sets:
                name = parameter_set.get("name")
                if name not in self.set_names:
                    self.set_names.append(name)
                chosen.append((binding.get("prefix", ""), mapping, entry, parameter_set, name))
        if any(name == self.parameter_set for *_, name in chosen):
            chosen = [c for c in chosen if c[-1] == self.parameter_set]
        for prefix, mapping, entry, parameter_set, name in chosen:
            if name not in self.applied:
                self.applied.append(name)
            for parameter in parameter_set.iterfind("ssv:Parameters/ssv:Parameter", NS):
                key = prefix + parameter.get("name")  # the prefix is prepended before mapping and resolution
                value = self.value(entry, parameter)
                if key in mapping:
                    key, value = mapping[key](key, value)
                self.assign(path, key, value, entry, parameter)

    def value(self, entry: str, parameter) -> Any:
        typed = [child for child in parameter if child.tag in {_q("ssv", t) for t in _TYPES}]
        if len(typed) != 1:
            raise self.error(entry, parameter, "needs exactly one typed value (ssv:Real, ssv:Integer, ...)")
        kind, text = typed[0].tag.split("}")[1], typed[0].get("value")
        if kind == "Real":
            number = float(text.replace("INF", "inf"))  # xs:double: INF, -INF, NaN
            return number
        if kind == "Integer":
            return int(text)
        if kind == "Boolean":
            return text.strip() in ("true", "1")
        if kind == "String":
            return text
        raise self.error(entry, typed[0], f"ssv:{kind} parameters are not supported")

    def mapping(self, binding) -> dict[str, Any]:
        """Parameter name in the set -> function(name, value) -> (variable name, value)."""
        mapping = binding.find("ssd:ParameterMapping", NS)
        if mapping is None:
            return {}
        if mapping.get("source") is not None:
            entry, file = self.entry_path(mapping.get("source"), SSD_NAME, mapping, "a parameter mapping")
            root = self.parse(entry, file, "SystemStructureParameterMapping.xsd", _q("ssm", "ParameterMapping"))
        else:
            entry, root = SSD_NAME, mapping.find("ssm:ParameterMapping", NS)
            if root is None:
                raise self.error(SSD_NAME, mapping, "needs a source or an inline ssm:ParameterMapping")
        out = {}
        for item in root.iterfind("ssm:MappingEntry", NS):
            out[item.get("source")] = self.transform(entry, item)
        return out

    def transform(self, entry: str, item):
        target = item.get("target")
        transformation = [child for child in item if child.tag.startswith(f"{{{NS['ssc']}}}")
                          and child.tag != _q("ssc", "Annotations")]
        if not transformation:
            return lambda name, value: (target, value)
        t = transformation[0]
        if t.tag == _q("ssc", "LinearTransformation"):
            factor, offset = float(t.get("factor", 1.0)), float(t.get("offset", 0.0))

            def linear(name, value):
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise self.error(entry, t, f"a linear transformation of {name} = {value!r}, not a number")
                return target, float(value) * factor + offset
            return linear
        if t.tag in (_q("ssc", "BooleanMappingTransformation"), _q("ssc", "IntegerMappingTransformation")):
            boolean = t.tag == _q("ssc", "BooleanMappingTransformation")
            convert = (lambda s: s.strip() in ("true", "1")) if boolean else int
            table = {convert(e.get("source")): convert(e.get("target")) for e in t.iterfind("ssc:MapEntry", NS)}
            return lambda name, value: (target, table.get(value, value))
        raise self.error(entry, t, f"{t.tag.split('}')[1]} is not supported")

    def assign(self, path: tuple[str, ...], key: str, value: Any, entry: str, parameter) -> None:
        """Set ``key`` of the component at ``path``, or, for a system, ``element.rest`` of its element."""
        while path not in self.components:
            children = sorted({p[len(path)] for p in list(self.components) + list(self.systems)
                               if len(p) > len(path) and p[:len(path)] == path}, key=len, reverse=True)
            child = next((c for c in children if key.startswith(c + ".")), None)
            if child is None:
                raise self.error(entry, parameter, f"name = {key!r}: a system's parameter is named "
                                                   f"'element.variable' (elements: {', '.join(sorted(children))})")
            path, key = path + (child,), key[len(child) + 1:]
        self.components[path]["values"][key] = value

    # -- flattening ---------------------------------------------------------------

    def flat_connections(self, names: dict[tuple[str, ...], str]) -> list[list[str]]:
        """Component output -> component input, following connections through systems' connectors."""
        sources: dict[tuple, list[tuple]] = {}
        for start, end, _ in self.edges:
            sources.setdefault(end, []).append(start)
            sources.setdefault(start, [])
        out = []
        for start, end, element in self.edges:
            if end[0] not in self.components:
                continue
            seen = set()
            while start[0] not in self.components:
                if start in seen:
                    raise self.error(SSD_NAME, element, "the connections through systems form a cycle")
                seen.add(start)
                feeding = sources.get(start, [])
                if not feeding:
                    start = None
                    break
                start = feeding[0]
            if start is None:
                logger.info("%s: %s: %s: the system connector is not fed; left unconnected",
                            self.package, SSD_NAME, _xpath(element))
                continue
            for key in (start, end):
                if key[1] not in {c for c, _ in self.components[key[0]]["connectors"]}:
                    raise self.error(SSD_NAME, element, f"{'.'.join(key[0])} has no connector {key[1]!r}")
            out.append([f"{names[start[0]]}.{start[1]}", f"{names[end[0]]}.{end[1]}"])
        return out


def _own_name(fmu: Path) -> str | None:
    """The name of this project's FMU ``fmu`` is (FMI 2.0, named after its model identifier, with the preset
    table ``resources/parameters.toml`` of either flavor), run as an own FMU (String parameters as in a
    scenario), or None for any other FMU (run from its file)."""
    from fmpy import read_model_description
    from tcpa_fmi.orchestration.names import name_problem

    try:
        md = read_model_description(str(fmu))
        with zipfile.ZipFile(fmu) as zf:
            has_presets = "resources/parameters.toml" in zf.namelist()
    except Exception:  # not readable here: the master reports it for the FMU file
        return None
    identifier = md.coSimulation.modelIdentifier if md.coSimulation is not None else None
    if md.fmiVersion == "2.0" and has_presets and identifier == fmu.stem and name_problem(identifier) is None:
        return identifier
    return None


def _experiment(root, reader: _Reader) -> tuple[float | None, float | None, Any]:
    experiment = root.find("ssd:DefaultExperiment", NS)
    if experiment is None:
        return None, None, None
    annotation = next((a for a in experiment.iterfind("ssd:Annotations/ssc:Annotation", NS)
                       if a.get("type") == ANNOTATION_TYPE), None)
    start, stop = (float(v) if v is not None else None for v in (experiment.get("startTime"),
                                                                   experiment.get("stopTime")))
    return start, stop, annotation


def _metrics(experiment, reader: _Reader, scenario: Scenario) -> tuple[MetricSpec, ...]:
    """The metrics of the annotation's ``Experiment`` element (its ``Metric`` children)."""
    metrics = []
    for m in experiment.iterfind(f"{{{TCPA_NS}}}Metric"):
        try:
            spec = MetricSpec(m.get("name"), m.get("kind"), (float(m.get("windowStart")), float(m.get("windowStop"))),
                              m.get("output"), m.get("reference"))
        except (TypeError, ValueError):
            raise reader.error(SSD_NAME, m, "a metric needs name, kind, output, reference, windowStart, "
                                            "windowStop") from None
        for signal in (spec.output, spec.reference):
            if signal.split(".")[0] not in scenario.components:
                raise reader.error(SSD_NAME, m, f"{signal!r}: no such component")
        if spec.window[1] > scenario.stop_time:
            logger.warning("%s: metric %s: its window ends after the stop time %g s; left out",
                           reader.package, spec.name, scenario.stop_time)
            continue
        metrics.append(spec)
    return tuple(metrics)


@contextmanager
def open_ssp(package: str | Path, parameter_set: str | None = None, stop_time: float | None = None,
             step_size: float | None = None) -> Iterator[SspSystem]:
    """Unpack and read an SSP 1.0 package; the unpacked files are removed when the block exits.

    Parameters
    ----------
    package : str or Path
        The ``.ssp`` file.
    parameter_set : str, optional
        On each element that has a parameter set of this name, apply only its bindings of that set
        (default: every binding).
    stop_time : float, optional
        [s], default: the ``ssd:DefaultExperiment``'s ``stopTime``.
    step_size : float, optional
        Communication step [s], default: the one ``export-ssp`` wrote in its annotation.

    Yields
    ------
    SspSystem

    Raises
    ------
    SspError
        A package that is not a zip, has no ``SystemStructure.ssd``, breaks the SSP 1.0 schema, names a
        missing entry, or uses what a scenario cannot express; no stop time or step size; an unknown
        ``parameter_set``.
    FmuFileError
        An archive entry with an absolute or ``..`` path or a link.
    ScenarioError
        A name that cannot become part of a path, or a system the scenario checks refuse.
    """
    from tcpa_fmi.orchestration.fmu_check import safe_extract

    package = Path(package)
    if not package.is_file() or not zipfile.is_zipfile(package):
        raise SspError(package, "(archive)", "(none)", "not an SSP package (a zip archive)")
    folder = Path(tempfile.mkdtemp(prefix="tcpa-fmi-ssp-"))
    try:
        unpacked = folder / "package"
        unpacked.mkdir()
        safe_extract(package, unpacked)
        yield _read(package, unpacked, parameter_set, stop_time, step_size)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _read(package: Path, unpacked: Path, parameter_set: str | None, stop_time: float | None,
          step_size: float | None) -> SspSystem:
    reader = _Reader(package, unpacked, parameter_set)
    if not (unpacked / SSD_NAME).is_file():
        raise SspError(package, SSD_NAME, "(none)", "the package has no SystemStructure.ssd")
    root = reader.parse(SSD_NAME, unpacked / SSD_NAME, "SystemStructureDescription.xsd",
                        _q("ssd", "SystemStructureDescription"))
    top = root.find("ssd:System", NS)
    reader.system(top, ())
    if not reader.components:
        raise reader.error(SSD_NAME, top, "the system has no FMU component")
    if parameter_set is not None and parameter_set not in reader.set_names:
        raise reader.error(SSD_NAME, "ssd:ParameterBindings", f"no parameter set named {parameter_set!r} "
                                                              f"(have: {', '.join(reader.set_names) or 'none'})")

    start, stop, annotation = _experiment(root, reader)
    tcpa = annotation.find(f"{{{TCPA_NS}}}Experiment") if annotation is not None else None
    if stop_time is None:
        if stop is None:
            raise reader.error(SSD_NAME, "ssd:DefaultExperiment", "no stopTime: give the stop time (--stop-time)")
        stop_time = stop
    if step_size is None:
        if tcpa is None or tcpa.get("stepSize") is None:
            raise reader.error(SSD_NAME, "ssd:DefaultExperiment",
                               "SSP 1.0 has no communication step and the package carries none (the annotation "
                               f"{ANNOTATION_TYPE!r} export-ssp writes): give the step size (--step-size)")
        step_size = float(tcpa.get("stepSize"))

    names: dict[tuple[str, ...], str] = {}
    for path in reader.components:
        flat = SEPARATOR.join(path)
        if flat in names.values():
            raise reader.error(SSD_NAME, reader.components[path]["element"],
                               f"flattened name {flat!r} is taken by another component")
        names[path] = flat

    own_dir = unpacked.parent / "own"
    own_dir.mkdir()
    components: dict[str, dict[str, Any]] = {}
    record = []
    for path, c in reader.components.items():
        own = _own_name(c["file"])
        if own is not None and not (own_dir / f"{own}.fmu").is_file():
            shutil.copyfile(c["file"], own_dir / f"{own}.fmu")
        fmu = own if own is not None and filecmp.cmp(c["file"], own_dir / f"{own}.fmu", shallow=False) else None
        components[names[path]] = {"fmu": fmu or str(c["file"].resolve()), "parameters": c["values"]}
        record += [f"{names[path]}.{n}" for n, kind in c["connectors"] if kind == "output"]

    system_name = root.get("name")
    case_name = (tcpa.get("case") if tcpa is not None and tcpa.get("case") else
                 parameter_set if parameter_set is not None else "nominal")
    check_name(case_name, f"{package}: {SSD_NAME}", "case (the parameter set's name)")
    data = {"id": system_name, "title": root.get("description") or system_name,
            "stop_time": float(stop_time), "start_time": float(start or 0.0), "step_size": float(step_size),
            "components": components, "connections": reader.flat_connections(names), "record": record}
    scenario = parse_scenario(Path(f"{package}: {SSD_NAME}"), data)
    exported = tcpa is not None
    if exported:
        scenario = replace(scenario, metrics=_metrics(tcpa, reader, scenario))
    if not math.isfinite(scenario.stop_time):
        raise reader.error(SSD_NAME, "ssd:DefaultExperiment", "stopTime must be finite")
    logger.info("%s: %d components, %d connections, parameter sets applied: %s", package, len(components),
                len(scenario.connections), ", ".join(reader.applied) or "none")
    return SspSystem(scenario, Case(case_name, {}, {}), own_dir, tuple(reader.set_names), exported)


def run_ssp(package: str | Path, out: str | Path | None = None, *, parameter_set: str | None = None,
            stop_time: float | None = None, step_size: float | None = None, loop: str = "native"):
    """Co-simulate an SSP 1.0 package (:func:`open_ssp`) and write its case as ``tcpa-fmi run`` does.

    Parameters
    ----------
    package : str or Path
        The ``.ssp`` file.
    out : str or Path, optional
        Results root: writes ``out/<system name>/<case>.csv`` (FMPy's CSV) and, for a package
        ``export-ssp`` wrote, ``metrics.json``.  Default: nothing is written.
    parameter_set, stop_time, step_size
        As for :func:`open_ssp` (stop time and step in s).
    loop : {"native", "python"}
        The master's loop.

    Returns
    -------
    scenario : Scenario
    case : Case
    result : numpy.ndarray
        FMPy's structured array: ``time`` [s] and one field per recorded output.
    metrics : dict of str to float
        The annotation's metrics (empty for a package another tool wrote).
    files : list of Path
        What was written.
    """
    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.names import inside
    from tcpa_fmi.orchestration.results import case_metrics, metrics_entry, write_case_csv, write_json

    with open_ssp(package, parameter_set, stop_time, step_size) as system:
        with Master(system.scenario, system.folder, loop=loop) as master:
            result = master.run_case(system.case)
    scenario, case = system.scenario, system.case
    metrics = case_metrics(scenario, result) if scenario.metrics else {}
    files = []
    if out is not None:
        target = inside(out, Path(out) / scenario.id)
        csv = inside(target, target / f"{case.name}.csv")
        write_case_csv(csv, result)
        files.append(csv)
        if metrics:
            write_json(target / "metrics.json", [metrics_entry(case, metrics)])
            files.append(target / "metrics.json")
    return scenario, case, result, metrics, files
