"""``resources/loop.cfg``: the loop plan in the line format ``loop.c`` reads (see its header comment).

Numbers are written with :func:`repr` (shortest round trip: C's ``strtod``
reads back the same double), strings percent-encoded so a line splits at
single spaces; a String value is prefixed with ``=`` so that the empty string
is a word too.
"""

from __future__ import annotations

import hashlib
import uuid
from dataclasses import dataclass
from urllib.parse import quote

from tcpa_fmi.orchestration.plan import LoopPlan, Setting

FORMAT = "2"
CONFIG_FILE = "loop.cfg"


@dataclass(frozen=True)
class EmbeddedFmu:
    """A component FMU inside the loop FMU, extracted into ``resources/<folder>/``."""

    fmi_version: int
    identifier: str
    token: str
    folder: str


def _value(setting: Setting) -> str:
    if setting.type == "R":
        return repr(float(setting.value))
    if setting.type in ("I", "B"):
        return str(int(setting.value))
    return "=" + quote(str(setting.value), safe="")  # "=" keeps the empty string a word


def _setting(setting: Setting) -> str:
    return f"{setting.type} {setting.vr} {_value(setting)}"


def config_lines(plan: LoopPlan, fmus: dict[str, EmbeddedFmu]) -> list[str]:
    """The lines of loop.cfg after the token line (the token is a hash of these)."""
    names = list(fmus)
    lines = [f"step {plan.step_size!r}",
             f"sizes {len(fmus)} {len(plan.components)} {plan.n_slots} {len(plan.outputs)} {len(plan.inputs)} "
             f"{len(plan.events)}"]
    for fmu in fmus.values():
        lines.append(f"fmu {fmu.fmi_version} {quote(fmu.identifier, safe='')} {quote(fmu.token, safe='')} "
                     f"{quote(fmu.folder, safe='')}")
    for c in plan.components:
        lines.append(f"component {quote(c.name, safe='')} {names.index(c.fmu)} {len(c.starts)} {len(c.state)} "
                     f"{len(c.inputs)} {len(c.feedthrough)}")
        lines += [f"start {_setting(s)}" for s in c.starts]
        lines += [f"state {p.vr} {p.slot}" for p in c.state]
        lines += [f"input {p.vr} {p.slot}" for p in c.inputs]
        lines += [f"feedthrough {p.vr} {p.slot}" for p in c.feedthrough]
    lines += [f"output {o.slot}" for o in plan.outputs]
    lines += [f"loop-input {i.slot}" for i in plan.inputs]  # start values: in the variable table
    lines += [f"event {e.k} {e.component} {_setting(e.setting)}" for e in plan.events]
    return lines


def instantiation_token(lines: list[str], fmi_version: int) -> str:
    """A GUID determined by the configuration and the FMI version."""
    digest = hashlib.sha256(f"fmi{fmi_version}\n".encode() + "\n".join(lines).encode()).hexdigest()
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"tcpa-fmi:loop:{digest}")) + "}"


def write_config(plan: LoopPlan, fmus: dict[str, EmbeddedFmu], fmi_version: int) -> tuple[str, str]:
    """(loop.cfg text, instantiation token) of a plan whose components use ``fmus`` (FMU name -> EmbeddedFmu)."""
    lines = config_lines(plan, fmus)
    token = instantiation_token(lines, fmi_version)
    return "\n".join([f"tcpa-loop-fmu {FORMAT}", f"token {quote(token, safe='')}", *lines]) + "\n", token
