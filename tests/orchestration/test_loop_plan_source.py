"""The C the loop FMU is compiled from: its plan (``loop_plan.c``) and its variable table (``model_interface.c/.h``).

Every scenario text that reaches them (names, tokens, folders, String values, descriptions and units in
comments) must come back from the compiled C byte for byte, whatever it holds (quotes, backslashes, ``*/``,
trigraphs, newlines, non-ASCII), and every double exactly: a C program compiled with the loop FMU's compiler
prints what it reads, and the test compares it with the Python values.
"""

from __future__ import annotations

import dataclasses
import math
import struct
import subprocess
from pathlib import Path

import pytest

from tcpa_fmi.fmu import fmi2
from tcpa_fmi.fmu.native_build import PLATFORMS, RUNTIME_DIR, zig_cc
from tcpa_fmi.fmu.variables import Variable
from tcpa_fmi.orchestration.errors import ScenarioError
from tcpa_fmi.orchestration.export_fmu.build import CORE_DIR, HERE, LoopInterface
from tcpa_fmi.orchestration.export_fmu.plan_source import EmbeddedFmu, PLAN_SOURCE, plan_source
from tcpa_fmi.orchestration.plan import LoopPlan, LoopVariable, PlanComponent, PlanEvent, Port, Setting

HOSTILE = ['say "hi"', "back\\slash\\", "end */ int evil = 1; /*", "tri??/graph??=", "new\nline\r\t",
           "non-ASCII: Ω µs °C \u00e9", "", "%s%n", "\\000 \\x41 \\101"]
"""Texts a scenario or a third-party FMU could carry into the C."""

DOUBLES = [0.0, -0.0, 0.1, -1 / 3, 1e-310, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 123456789.125,
           math.pi, math.inf, -math.inf]
"""Reals whose every bit must survive, subnormals and the extremes among them (NaN is checked apart)."""

HOST = next(p for p in PLATFORMS if p.folder == "linux64")

HARNESS = r"""
#include <stdio.h>
#include <string.h>
#include "loop_plan.h"

static void text(const char *s) {  /* the bytes as hex, one line */
    if (!s) { printf("NULL\n"); return; }
    printf("=");
    for (; *s; s++) printf("%02x", (unsigned char)*s);
    printf("\n");
}

static void setting(const LoopSetting *s) {
    unsigned long long bits;
    memcpy(&bits, &s->real, sizeof(bits));
    printf("%c %u %016llx %d ", s->type, s->vr, bits, s->integer);
    text(s->string);
}

int main(void) {
    size_t i, j;
    unsigned long long bits;
    memcpy(&bits, &LOOP_PLAN.step, sizeof(bits));
    printf("%016llx %zu %zu %zu %zu %zu %zu\n", bits, LOOP_PLAN.n_fmus, LOOP_PLAN.n_components, LOOP_PLAN.n_slots,
           LOOP_PLAN.n_outputs, LOOP_PLAN.n_inputs, LOOP_PLAN.n_events);
    for (i = 0; i < LOOP_PLAN.n_fmus; i++) {
        printf("%d\n", LOOP_PLAN.fmus[i].fmi_version);
        text(LOOP_PLAN.fmus[i].identifier);
        text(LOOP_PLAN.fmus[i].token);
        text(LOOP_PLAN.fmus[i].folder);
    }
    for (i = 0; i < LOOP_PLAN.n_components; i++) {
        const LoopComponent *c = &LOOP_PLAN.components[i];
        const CosimComponent *p = &c->ports;
        text(c->name);
        printf("%zu %zu %zu %zu %zu %zu %zu\n", c->fmu, c->n_start, p->n_state, p->state_slot, p->n_feedthrough,
               p->feedthrough_slot, p->n_inputs);
        for (j = 0; j < c->n_start; j++) setting(&c->start[j]);
        for (j = 0; j < p->n_state; j++) printf("s %u\n", p->state_vr[j]);
        for (j = 0; j < p->n_feedthrough; j++) printf("f %u\n", p->feedthrough_vr[j]);
        for (j = 0; j < p->n_inputs; j++) printf("i %u %zu\n", p->input_vr[j], p->input_slot[j]);
    }
    for (i = 0; i < LOOP_PLAN.n_outputs; i++) printf("o %zu\n", LOOP_PLAN.output_slot[i]);
    for (i = 0; i < LOOP_PLAN.n_inputs; i++) printf("l %zu\n", LOOP_PLAN.input_slot[i]);
    for (i = 0; i < LOOP_PLAN.n_events; i++) {
        printf("e %lld %zu ", LOOP_PLAN.events[i].k, LOOP_PLAN.events[i].component);
        setting(&LOOP_PLAN.events[i].value);
    }
    return 0;
}
"""


def _hex(text: str | None) -> str:
    return "NULL" if text is None else "=" + text.encode("utf-8").hex()


def _bits(value: float) -> str:
    return struct.pack("<d", value)[::-1].hex()


def _expected_setting(s: Setting) -> str:
    real = _bits(float(s.value)) if s.type == "R" else _bits(0.0)
    integer = int(s.value) if s.type in ("I", "B") else 0
    return f"{s.type} {s.vr} {real} {integer} {_hex(str(s.value) if s.type == 'S' else None)}"


def _compile_and_run(folder: Path, sources: dict[str, str], include: list[Path]) -> list[str]:
    """Write ``sources`` into ``folder``, compile them into a program for this machine with zig cc, run it."""
    for name, text in sources.items():
        (folder / name).write_text(text, encoding="utf-8")
    program = folder / "harness"
    flags = ["-std=c99", "-Wall", "-Werror", "-ffp-contract=off", "-I", str(folder)]
    flags += [arg for path in include for arg in ("-I", str(path))]
    done = zig_cc(HOST.target, [*flags, "-o", str(program), *[str(folder / n) for n in sources if n.endswith(".c")]])
    assert done.returncode == 0, done.stderr
    return subprocess.run([str(program)], capture_output=True, text=True, check=True).stdout.splitlines()


def _hostile_plan() -> tuple[LoopPlan, dict[str, EmbeddedFmu]]:
    strings = [Setting(f"s{i}", "S", 100 + i, text) for i, text in enumerate(HOSTILE)]
    reals = [Setting(f"r{i}", "R", 200 + i, value) for i, value in enumerate(DOUBLES)]
    ints = [Setting("n", "I", 300, -2 ** 31), Setting("m", "I", 301, 2 ** 31 - 1), Setting("b", "B", 302, True)]
    fmus = {f"Fmu{i}": EmbeddedFmu(2, text, "{" + text + "}", f"folder {text}") for i, text in enumerate(HOSTILE[:4])}
    components = (
        PlanComponent(HOSTILE[0], "Fmu0", tuple(strings), (Port("y", 7, 0), Port("z", 8, 1)), (), ()),
        PlanComponent(HOSTILE[2], "Fmu3", tuple(reals + ints), (), (Port("u", 1, 0), Port("w", 2, 3)),
                      (Port("v", 9, 2),)),
    )
    events = (PlanEvent(0, 1, Setting("r0", "R", 200, -0.0)), PlanEvent(45000, 0, Setting("s1", "S", 101, HOSTILE[3])),
              PlanEvent(2 ** 40, 1, Setting("n", "I", 300, 7)))
    outputs = tuple(LoopVariable(f"{HOSTILE[0]}.y{i}", i, "V", HOSTILE[2]) for i in range(3))
    inputs = (LoopVariable("x.u", 3, None, HOSTILE[1], 0.5),)
    plan = LoopPlan(HOSTILE[2], HOSTILE[4], 0.0, 0.001, 20.0, components, 4, outputs, inputs, events, (), ())
    return plan, fmus


def test_every_text_and_double_of_the_plan_comes_back_from_the_compiled_c(tmp_path):
    plan, fmus = _hostile_plan()
    lines = _compile_and_run(tmp_path, {PLAN_SOURCE: plan_source(plan, fmus, Path("hostile.toml")),
                                        "harness.c": HARNESS}, [HERE, CORE_DIR])
    expected = [f"{_bits(plan.step_size)} {len(fmus)} 2 4 3 1 3"]
    for f in fmus.values():
        expected += [str(f.fmi_version), _hex(f.identifier), _hex(f.token), _hex(f.folder)]
    names = list(fmus)
    for c in plan.components:
        first_state = c.state[0].slot if c.state else 0
        first_ft = c.feedthrough[0].slot if c.feedthrough else 0
        expected += [_hex(c.name), f"{names.index(c.fmu)} {len(c.starts)} {len(c.state)} {first_state} "
                                   f"{len(c.feedthrough)} {first_ft} {len(c.inputs)}"]
        expected += [_expected_setting(s) for s in c.starts]
        expected += [f"s {p.vr}" for p in c.state] + [f"f {p.vr}" for p in c.feedthrough]
        expected += [f"i {p.vr} {p.slot}" for p in c.inputs]
    expected += [f"o {o.slot}" for o in plan.outputs] + [f"l {i.slot}" for i in plan.inputs]
    expected += [f"e {e.k} {e.component} {_expected_setting(e.setting)}" for e in plan.events]
    assert lines == expected


def test_a_nan_start_value_stays_a_nan(tmp_path):
    plan, fmus = _hostile_plan()
    component = plan.components[1]
    nan = PlanComponent(component.name, component.fmu, (Setting("r", "R", 5, math.nan),), (), component.inputs,
                        component.feedthrough)
    source = plan_source(dataclasses.replace(plan, components=(plan.components[0], nan), events=()), fmus,
                         Path("nan.toml"))
    [line] = [line for line in _compile_and_run(tmp_path, {PLAN_SOURCE: source, "harness.c": HARNESS},
                                                 [HERE, CORE_DIR]) if line.startswith("R 5 ")]
    bits = int(line.split()[2], 16)
    assert math.isnan(struct.unpack("<d", struct.pack("<Q", bits))[0])


def test_an_integer_outside_32_bits_is_refused_naming_the_component_and_variable():
    plan, fmus = _hostile_plan()
    component = plan.components[1]
    big = PlanComponent("controller", component.fmu, (Setting("n", "I", 300, 2 ** 31),), (), component.inputs,
                        component.feedthrough)
    with pytest.raises(ScenarioError, match=r"scen\.toml: components\.controller: n = 2147483648: is outside the "
                                            r"range of a 32-bit Integer"):
        plan_source(dataclasses.replace(plan, components=(plan.components[0], big), events=()), fmus,
                    Path("scen.toml"))


def test_variable_names_descriptions_and_string_starts_come_back_from_the_compiled_variable_table(tmp_path):
    """model_interface.h (descriptions and units in comments) and model_interface.c (names, String starts), as the
    generator writes them for the loop FMU and the native FMUs."""
    names = ['a"b', "c\\d", "e*/f", "g??/h", "i\nj", "k.Ω"]
    variables = [Variable(name, "output", "Real", "V", HOSTILE[i % len(HOSTILE)], depends_on=())
                 for i, name in enumerate(names)]
    variables += [Variable(f"p{i}", "parameter", "String", "", text, text) for i, text in enumerate(HOSTILE)]
    variables += [Variable("q", "parameter", "Real", "s", "*/ evil(); /*", 0.1)]
    for table in (fmi2.NativeInterface("Hostile", "*/", tuple(variables), {}),
                  LoopInterface("Hostile", "*/", tuple(variables), {}, token="{t}")):
        harness = "\n".join([
            '#include <stdio.h>', '#include <string.h>', '#include "runtime.h"',
            "static void text(const char *s) { printf(\"=\"); for (; *s; s++) printf(\"%02x\", (unsigned char)*s);"
            " printf(\"\\n\"); }",
            "int main(void) {", "    Variables var;", "    int i;", "    unsigned long long bits;",
            "    memset(&var, 0, sizeof(var));", "    tcpa_set_start_values(&var);",
            "    for (i = 0; i < TCPA_N_VARIABLES; i++) text(TCPA_VARIABLES[i].name);",
            *[f"    text(var.p{i});" for i in range(len(HOSTILE))],
            "    memcpy(&bits, &var.q, sizeof(bits));", '    printf("%016llx\\n", bits);', "    return 0;", "}", ""])
        folder = tmp_path / type(table).__name__
        folder.mkdir()
        lines = _compile_and_run(folder, {"model_interface.h": fmi2.interface_header(table),
                                          "model_interface.c": fmi2.interface_source(table), "harness.c": harness},
                                 [RUNTIME_DIR])
        assert lines == [_hex(v.name) for v in variables] + [_hex(text) for text in HOSTILE] + [_bits(0.1)]
