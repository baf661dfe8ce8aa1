"""Write one case of a scenario as a loop FMU (see :mod:`tcpa_fmi.orchestration.export_fmu`)."""

from __future__ import annotations

import logging
import re
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from fmpy import read_model_description

from tcpa_fmi.orchestration.errors import MissingFmuError, ScenarioError
from tcpa_fmi.orchestration.export_fmu.build import interface, loop_libraries, source_files, stage_sources
from tcpa_fmi.orchestration.export_fmu.plan_source import EmbeddedFmu, instantiation_token, plan_source
from tcpa_fmi.orchestration.master import Master
from tcpa_fmi.orchestration.names import check_name
from tcpa_fmi.orchestration.plan import ExportOptionError, LoopPlan, make_plan
from tcpa_fmi.orchestration.results import atomic_path
from tcpa_fmi.orchestration.scenario import Case, Scenario
from tcpa_fmi.orchestration.scenario import find_case as scenario_case
from tcpa_fmi.fmu import fmi2, fmi3
from tcpa_fmi.fmu.native_build import PLATFORMS_OF, Platform
from tcpa_fmi.fmu.reproducible import write_zip
from tcpa_fmi.locations import fmi3_dir

logger = logging.getLogger(__name__)

FMI_VERSIONS = (2, 3)


@dataclass(frozen=True)
class ExportedFmu:
    """What :func:`export_fmu` wrote."""

    path: Path
    fmi_version: int
    token: str
    identifier: str
    plan: LoopPlan
    platforms: tuple[str, ...]
    """FMI platform folders of the loop's binaries."""


HOST = "host"
"""``--platform`` name of the platform this Python runs on (FMPy's platform names)."""


def host_folder(fmi_version: int) -> str:
    """The FMI platform folder of this machine for ``fmi_version`` (``linux64``, ``x86_64-linux``, ...), as FMPy
    names it when it loads a binary."""
    import fmpy

    return fmpy.platform if fmi_version == 2 else fmpy.platform_tuple


def select_platforms(scenario: Scenario, names: Sequence[str], fmi_version: int) -> tuple[Platform, ...] | None:
    """The loop binaries ``--platform`` asks for: FMI platform folders of ``fmi_version`` or ``host``; none: all.

    Raises
    ------
    ExportOptionError
        Naming ``--platform`` and the value: not a platform of the version, or a host the loop is not built for.
    """
    if not names:
        return None
    known = {p.folder: p for p in PLATFORMS_OF[fmi_version]}
    chosen: list[Platform] = []
    for name in names:
        folder = host_folder(fmi_version) if name == HOST else name
        if folder not in known:
            what = f"this machine's platform {folder!r}" if name == HOST else "not a platform"
            raise ExportOptionError(scenario.path, "--platform", name,
                                    f"{what} of the FMI {fmi_version}.0 loop FMU (platforms: "
                                    f"{', '.join(known)}, or {HOST})")
        if known[folder] not in chosen:
            chosen.append(known[folder])
    return tuple(chosen)


def find_case(scenario: Scenario, case: Case | str | None) -> Case:
    """The case named ``case`` (None: the first); :class:`ExportOptionError` naming ``--case`` if there is none."""
    return scenario_case(scenario, case, "--case", ExportOptionError)


def model_identifier(scenario: Scenario) -> str:
    """The loop FMU's modelIdentifier: the scenario id as a C identifier, with ``_loop``."""
    name = re.sub(r"\W", "_", scenario.id)
    return f"{'_' if name[:1].isdigit() else ''}{name}_loop"


def _component_fmus(scenario: Scenario, folder: Path, fmi_version: int) -> dict[str, Path]:
    files = {c.fmu: folder / f"{c.fmu}.fmu" for c in scenario.components.values()}
    missing = [f"components.{name}.fmu = {c.fmu!r}" for name, c in scenario.components.items()
               if not files[c.fmu].is_file()]
    if missing:
        hint = "tcpa-fmi build" if fmi_version == 2 else "tcpa-fmi build --fmi 3"
        raise MissingFmuError(f"{scenario.path}: {'; '.join(missing)}: no such FMI {fmi_version}.0 FMU in {folder} "
                              f"(run `{hint}`)")
    return files


def _readme(plan: LoopPlan, scenario: Scenario, fmi_version: int) -> str:
    lines = [f"# {plan.scenario}, case {plan.case}", "",
             f"Written by `tcpa-fmi export-fmu` (FMI {fmi_version}.0 co-simulation).  {scenario.title}", "",
             f"Communication step {plan.step_size!r} s (each step of this FMU is a whole multiple of it), "
             "Gauss-Seidel along the signal flow as tcpa-fmi's master: components in this order:", ""]
    lines += [f"- `{c.name}`: {c.fmu} ({len(c.starts)} start values)" for c in plan.components]
    lines += ["", "Connections:", ""]
    lines += [f"- `{s}` -> `{t}`" for s, t in scenario.connections
              if s.split(".")[0] not in plan.dropped and t.split(".")[0] not in plan.dropped
              and t not in {i.name for i in plan.inputs}]
    if plan.inputs:
        lines += ["", "Inputs (component inputs made inputs of this FMU):", ""]
        lines += [f"- `{i.name}` [{i.unit or '-'}], start {i.start!r}" for i in plan.inputs]
    if plan.dropped:
        lines += ["", f"Left out (their outputs only fed the inputs above): {', '.join(plan.dropped)}"]
    lines += ["", "Outputs:", ""] + [f"- `{o.name}` [{o.unit or '-'}]: {o.description}" for o in plan.outputs]
    if plan.events:
        lines += ["", "Events (set at the communication point k, t = k h from the start time):", ""]
        names = [c.name for c in plan.components]
        lines += [f"- k = {e.k}: `{names[e.component]}.{e.setting.variable}` = {e.setting.value!r}"
                  for e in plan.events]
    return "\n".join(lines) + "\n"


def export_fmu(scenario: Scenario, case: Case | str | None, fmu_dir: Path, path: Path, fmi_version: int = 2,
               inputs: Sequence[str] = (), platforms: Sequence[Platform] | None = None) -> ExportedFmu:
    """Write one case of ``scenario`` as a co-simulation FMU at ``path`` (atomically).

    Parameters
    ----------
    scenario : Scenario
    case : Case or str or None
        The case or its name; None: the first case.
    fmu_dir : Path
        A build folder as ``tcpa-fmi build`` writes it: FMI 2.0 ``<Name>.fmu`` in it (the master reads
        them for the signal-flow order and the start values, as ``tcpa-fmi run`` does), FMI 3.0 in
        ``fmu_dir/fmi3``.
    path : Path
        The ``.fmu`` to write.
    fmi_version : {2, 3}
        FMI version of the loop FMU and of the component FMUs it contains.
    inputs : sequence of str
        Component inputs (``component.variable``) that become inputs of the loop FMU.
    platforms : sequence of Platform, optional
        Binaries of the loop (default: every platform of the native FMUs of ``fmi_version``).

    Returns
    -------
    ExportedFmu

    Raises
    ------
    ExportOptionError
        If the case or an input does not exist.
    ScenarioError
        If the scenario does not match its FMUs, or an event sets a replaced input.
    MissingFmuError
        If a component FMU has not been built.
    """
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"FMI version {fmi_version!r} is not one of {', '.join(map(str, FMI_VERSIONS))}")
    chosen = find_case(scenario, case)
    fmu_dir = Path(fmu_dir)
    with Master(scenario, fmu_dir) as master:
        resolved = master.resolve(chosen)  # the start values and events run would use
    files = _component_fmus(scenario, fmu_dir if fmi_version == 2 else fmi3_dir(fmu_dir), fmi_version)
    by_fmu = {fmu: read_model_description(str(file)) for fmu, file in files.items()}
    for fmu, md in by_fmu.items():
        if md.fmiVersion != f"{fmi_version}.0" or md.coSimulation is None:
            raise ScenarioError(scenario.path, "fmu", str(files[fmu]),
                                f"is FMI {md.fmiVersion}{'' if md.coSimulation else ' without co-simulation'}; "
                                f"the FMI {fmi_version}.0 loop FMU needs FMI {fmi_version}.0 co-simulation FMUs")
        check_name(md.coSimulation.modelIdentifier, files[fmu], "modelIdentifier")  # names its embedded binaries
    plan = make_plan(scenario, chosen, resolved, {name: by_fmu[c.fmu] for name, c in scenario.components.items()},
                     inputs)
    used = list(dict.fromkeys(c.fmu for c in plan.components))
    embedded = {fmu: EmbeddedFmu(fmi_version, by_fmu[fmu].coSimulation.modelIdentifier,
                                 by_fmu[fmu].instantiationToken if fmi_version == 3 else by_fmu[fmu].guid, fmu)
                for fmu in used}
    plan_text = plan_source(plan, embedded, scenario.path)
    token = instantiation_token(plan_text, fmi_version)
    identifier = model_identifier(scenario)
    table = interface(plan, identifier, token)
    entries = {"modelDescription.xml": fmi2.model_description(table, source_files(2)) if fmi_version == 2
               else fmi3.model_description(table),
               "documentation/readme.md": _readme(plan, scenario, fmi_version).encode()}
    if fmi_version == 3:
        entries["sources/buildDescription.xml"] = fmi3.build_description(table, source_files(3), ("m", "dl"))
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_loop_") as staged, atomic_path(path) as tmp:
        sources = stage_sources(table, plan_text, fmi_version, Path(staged))
        libraries = loop_libraries(Path(staged), fmi_version, identifier, platforms)
        entries.update({f"binaries/{platform.folder}/{identifier}{platform.suffix}": library.read_bytes()
                        for platform, library in libraries.items()})
        entries.update({f"sources/{source.name}": source.read_bytes() for source in sources})
        for fmu in used:
            entries.update(_embedded(files[fmu], fmu, embedded[fmu], [p.folder for p in libraries]))
        write_zip(entries, tmp)
    logger.info("wrote %s (%s, case %s, FMI %d.0)", path, scenario.id, chosen.name, fmi_version)
    return ExportedFmu(path, fmi_version, token, identifier, plan, tuple(p.folder for p in libraries))


def _embedded(fmu_file: Path, folder: str, fmu: EmbeddedFmu, platforms: list[str]) -> dict[str, bytes]:
    """The FMU's files as the loop FMU's ``resources/<folder>/...`` (the loop extracts nothing itself)."""
    with zipfile.ZipFile(fmu_file) as source:
        names = source.namelist()
        lacking = [p for p in platforms if not any(n.startswith(f"binaries/{p}/{fmu.identifier}.") for n in names)]
        if lacking:
            logger.warning("%s has no binary for %s: the loop FMU cannot run there", fmu_file, ", ".join(lacking))
        return {f"resources/{folder}/{info.filename}": source.read(info.filename)
                for info in source.infolist() if not info.is_dir()}
