"""The deployed package of one model: a freestanding C99 folder (see :mod:`tcpa_fmi.orchestration.deploy`).

Layout of ``DIR``::

    model.c                      the FMU's model.c (byte for byte)
    core.c tcpa_math.c lti_block.c runtime.h tcpa_math.h clock.h lti_block.h prefix.h controllers.h
                                 the runtime's core, as in the FMU's sources/ (byte for byte)
    model_interface.h            generated: the FMU's Variables struct, TCPA_FREESTANDING
    tcpa_<Name>.h tcpa_<Name>.c  generated: the interface, the parameters baked in
    freestanding/                <math.h>, <string.h>, <stdlib.h>, <stdio.h> and libc.c for a target without a C
                                 library (a hosted build uses its own)
    README.md                    units, Ts, parameters and their provenance, build lines, resource figures

The interface (``tcpa_<Name>.h``): the instance type ``tcpa_<Name>`` (storage the caller owns),
``TCPA_<Name>_N_INPUTS`` / ``_N_OUTPUTS`` in the order of the FMU's variable table, ``tcpa_<Name>_init``
(parameters checked as the FMU checks them; 0 = OK), ``tcpa_<Name>_outputs`` (the outputs at the current sample,
without advancing: the outputs of a model that depend on its state only, read before the loop's other
components are stepped), ``tcpa_<Name>_step`` (one sample at ``TCPA_<Name>_TS``: outputs at t_k, then the state
to t_k + Ts, as the FMU's step at t_k), ``tcpa_<Name>_reset`` and ``tcpa_<Name>_message``.
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import subprocess
import tempfile
import tomllib
from pathlib import Path
from typing import Any, Mapping

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.files import toml_table
from tcpa_fmi.fmu import fmi2
from tcpa_fmi.fmu.build import load_interface, resolve_parameters
from tcpa_fmi.fmu.native_build import (COMMON_DIR, COMMON_HEADERS, CORE_HEADERS, CORE_SOURCES, MODEL_SOURCE,
                                       RUNTIME_DIR, defines_feedthrough_outputs, interface_of, zig_cc)
from tcpa_fmi.locations import fmu_sources_dir
from tcpa_fmi.presets import preset_sources

logger = logging.getLogger(__name__)

CONTROLLERS = ("PiController", "DobPiController", "ImcController", "AntagonisticP", "Pid2Dof", "ArmPiAw")
"""The controllers a user deploys."""
DEPLOYABLE = (*CONTROLLERS, "Reference", "TcpaPlant")
"""Every model ``tcpa-fmi deploy`` packages: the six controllers, and the reference and plant of an on-target loop."""

STEP = 0.001
"""The communication step [s] of a model without a sample period of its own (Reference, TcpaPlant): 1 ms."""
FREESTANDING_DIR = RUNTIME_DIR / "freestanding"
"""The C library subset of a bare-metal target (``fmus/runtime/freestanding``)."""
FREESTANDING_FILES = ("math.h", "string.h", "stdlib.h", "stdio.h", "libc.c")

ERROR_CODES = (("OK", "no error"),
               ("E_PARAMETERS", "invalid parameter"),
               ("E_INPUT", "an input is not finite"),
               ("E_OUTPUT", "an output is not finite"),
               ("E_STEP", "the step failed"),
               ("E_STORAGE", "the instance storage is too small for this compiler's layout"))
"""The return codes of init and step (0, 1, ...), with their static messages."""


class DeployError(TcpaFmiError, ValueError):
    """A deploy request that cannot be met: an unknown model or target, a parameter, an output folder in use."""


class DeployBuildError(TcpaFmiError, RuntimeError):
    """A deployed package failed to compile or link (the compiler's output in the message)."""

    exit_code = EXIT_FAILED


def model_of(preset: str | Path, fmu: str | None) -> str:
    """The model to deploy: ``fmu``, or the ``[design].fmu`` of a preset written by ``tcpa-fmi design``.

    Raises
    ------
    DeployError
        If neither names a model of :data:`DEPLOYABLE`.
    """
    name = fmu
    if name is None:
        path = Path(preset)
        if path.suffix == ".toml" and path.is_file():
            try:
                data = tomllib.loads(path.read_text(encoding="utf-8"))
            except tomllib.TOMLDecodeError as exc:
                raise DeployError(f"{path}: not valid TOML: {exc}") from None
            design = data.get("design")
            name = design.get("fmu") if isinstance(design, dict) else None
            if not isinstance(name, str):
                raise DeployError(f"{path}: no [design].fmu (a preset written by tcpa-fmi design names its FMU); "
                                  f"give the model with --fmu NAME, one of {', '.join(DEPLOYABLE)}")
        else:
            raise DeployError(f"preset {str(preset)!r}: a thesis preset needs --fmu NAME, one of {', '.join(DEPLOYABLE)}")
    if name not in DEPLOYABLE:
        raise DeployError(f"--fmu {name!r} is not a deployable model: one of {', '.join(DEPLOYABLE)}")
    return name


def c_double(value: float) -> str:
    """``value`` as an exact C99 literal (hexadecimal for a finite value)."""
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return f"{value.hex()} /* {value!r} */"


def c_value(value: Any, type_: str) -> str:
    """A start value as a C initializer of its Variables field."""
    if type_ == "Real":
        return c_double(float(value))
    if type_ in ("Integer", "Boolean"):
        return str(int(value))
    return fmi2.c_string(str(value))


def starts_of(name: str, preset: str | Path, parameters: Mapping[str, Any] | None) -> tuple[Any, dict[str, Any]]:
    """The FMU's interface and its parameter values: its thesis preset, ``preset``'s table, then ``parameters``."""
    interface = load_interface(fmu_sources_dir() / name)
    starts = resolve_parameters(interface, preset)
    declared = {v.name: v for v in interface.variables if v.causality == "parameter"}
    for key, value in (parameters or {}).items():
        if key not in declared:
            raise DeployError(f"parameter {key!r} = {value!r}: {name} has no parameter {key!r} "
                              f"(has: {', '.join(sorted(declared))})")
        starts[key] = value
    return interface, starts


def _probe_storage(folder: Path, name: str) -> int:
    """The bytes an instance of the package in ``folder`` needs on the host (64-bit pointers: an upper bound for a
    32-bit target, whose doubles align the same), rounded up to 8."""
    with tempfile.TemporaryDirectory(prefix="tcpa_fmi_deploy_probe_") as tmp:
        probe = Path(tmp) / "probe.c"
        probe.write_text(f'#include <stdio.h>\n#include "tcpa_{name}.c"\n#include "model.c"\n'
                         + "".join(f'#include "{f}"\n' for f in CORE_SOURCES)
                         + 'int main(void) { printf("%u\\n", (unsigned)(sizeof(Deployed) - sizeof(double) + '
                         'MODEL_STATE_SIZE)); return 0; }\n', encoding="utf-8")
        exe = Path(tmp) / "probe"
        done = zig_cc("x86_64-linux-gnu", ["-std=c99", "-O0", "-w", "-I", str(folder.resolve()),
                                           "-o", str(exe.resolve()), str(probe.resolve()), "-lm"])
        if done.returncode != 0:
            raise DeployBuildError(f"the deployed {name} failed to compile on the host:\n{done.stderr.strip()}")
        size = int(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)
    return (size + 7) // 8 * 8


def sample_period_of(interface, starts: dict[str, Any]) -> float:
    """One step of the package [s]: a discrete block's ``Ts``, else :data:`STEP`."""
    nat = interface_of(interface, starts)
    ts = [nat.start(v) for v in nat.variables if v.name == "Ts" and v.causality == "parameter"]
    return float(ts[0]) if ts else STEP


def interface_header(name: str, interface, starts: dict[str, Any], storage: int) -> str:
    """Text of ``tcpa_<Name>.h``."""
    inputs = [v for v in interface.variables if v.causality == "input"]
    outputs = [v for v in interface.variables if v.causality == "output"]
    ts = sample_period_of(interface, starts)
    n = name
    lines = [f"/* tcpa_{n}.h: the deployed {n} (generated by tcpa-fmi deploy; see README.md). */",
             f"#ifndef TCPA_{n}_H", f"#define TCPA_{n}_H", "",
             f"#define TCPA_{n}_N_INPUTS {len(inputs)}",
             *[f"#define TCPA_{n}_IN_{fmi2.c_name(v.name)} {i} /* {fmi2.c_comment(v.full_description)} */"
               for i, v in enumerate(inputs)],
             f"#define TCPA_{n}_N_OUTPUTS {len(outputs)}",
             *[f"#define TCPA_{n}_OUT_{fmi2.c_name(v.name)} {i} /* {fmi2.c_comment(v.full_description)} */"
               for i, v in enumerate(outputs)],
             f"/* the sample period [s]: one step of tcpa_{n}_step */",
             f"#define TCPA_{n}_TS {c_double(ts)}", "",
             "/* the return codes of init and step */",
             *[f"#define TCPA_{n}_{code} {i} /* {text} */" for i, (code, text) in enumerate(ERROR_CODES)], "",
             "/* The instance: its storage is the caller's (static or on the stack), nothing is allocated. */",
             "typedef struct {",
             "    union {",
             "        double align_double;",
             "        long long align_long;",
             "        void *align_pointer;",
             f"        unsigned char bytes[{storage}];",
             "    } storage;",
             f"}} tcpa_{n};", "",
             "/* The parameters baked in, checked as the FMU checks them; state at rest at t = 0.  0 = OK. */",
             f"int tcpa_{n}_init(tcpa_{n} *c);",
             f"/* The outputs at the current sample t_k from the state and in[] (TCPA_{n}_N_INPUTS values), into out[]",
             " * (TCPA_{0}_N_OUTPUTS values), the state not advanced; 0 = OK. */".format(n),
             f"int tcpa_{n}_outputs(tcpa_{n} *c, const double *in, double *out);",
             f"/* One sample: the outputs at t_k into out[], then the state to t_k + TCPA_{n}_TS with in[] held; 0 = OK. */",
             f"int tcpa_{n}_step(tcpa_{n} *c, const double *in, double *out);",
             "/* Back to the state after init (t = 0). */",
             f"void tcpa_{n}_reset(tcpa_{n} *c);",
             "/* The static message of the last failure: the first problem's text (its format, the values not",
             " * formatted), or the return code's. */",
             f"const char *tcpa_{n}_message(const tcpa_{n} *c);", "",
             "#endif", ""]
    return "\n".join(lines)


def interface_source(name: str, interface, starts: dict[str, Any]) -> str:
    """Text of ``tcpa_<Name>.c``: the start values baked in and the five functions over the core's hooks."""
    n = name
    inputs = [v for v in interface.variables if v.causality == "input"]
    outputs = [v for v in interface.variables if v.causality == "output"]
    nat = interface_of(interface, starts)
    fields = [f"    .{fmi2.c_name(v.name)} = {c_value(nat.start(v), v.type)}," for v in nat.all_variables
              if nat.start(v) is not None]
    set_inputs = [f"        if (!isfinite(in[{i}])) return TCPA_{n}_E_INPUT;\n"
                  f"        v->{fmi2.c_name(v_.name)} = in[{i}];" for i, v_ in enumerate(inputs)]
    get_outputs = [f"    out[{i}] = v->{fmi2.c_name(v_.name)};\n    check += out[{i}] * 0.0;"
                   for i, v_ in enumerate(outputs)]
    return f"""/* tcpa_{n}.c: the deployed {n} over the runtime's core (generated by tcpa-fmi deploy; see README.md).
 * The same calls in the same order as the FMU's step at t_k (fmus/runtime/instance.c): the inputs set, the
 * outputs computed (model_outputs), then the state advanced over one sample (model_advance). */
#include "tcpa_{n}.h"

#include <math.h>

#include "runtime.h"

/* The instance in the caller's storage: the core's Instance, then the model's data (MODEL_STATE_SIZE bytes). */
typedef struct {{
    Instance inst;
    double k;           /* the sample k, counted in a double (exact below 2^53; the co-simulation's (double)k
                         * without a 64-bit integer conversion, which no FPU instruction does) */
    int ready;          /* init succeeded */
    int code;           /* the last return code */
    double model[1];    /* ModelData from here on (MODEL_STATE_SIZE bytes) */
}} Deployed;

#define DEPLOYED(c) ((Deployed *)(void *)(c)->storage.bytes)

/* The preset's parameter values and the variables' start values. */
static const Variables START = {{
{chr(10).join(fields)}
}};

static const char *const MESSAGES[] = {{{", ".join(fmi2.c_string(text) for _, text in ERROR_CODES)}}};

/* The sample period of a discrete block (its Ts), else the package's step of 1 ms. */
static double sample_period(Instance *inst) {{
    const double ts = model_sample_period(inst);
    return ts > 0.0 ? ts : TCPA_{n}_TS;
}}

static int fail(Deployed *d, int code) {{
    d->code = code;
    return code;
}}

int tcpa_{n}_init(tcpa_{n} *c) {{
    Deployed *d = DEPLOYED(c);
    size_t i;
    for (i = 0; i < sizeof(c->storage.bytes); i++) c->storage.bytes[i] = 0;
    if (sizeof(Deployed) - sizeof(d->model) + MODEL_STATE_SIZE > sizeof(c->storage.bytes))
        return fail(d, TCPA_{n}_E_STORAGE);
    d->inst.model = d->model;
    d->inst.core.var = START;
    d->inst.core.next_event = INFINITY;
    d->inst.core.outputs_stale = 1;
    d->inst.mode = MODE_INITIALIZATION;
    if (model_configure(&d->inst) != 0) {{
        d->inst.mode = MODE_ERROR;
        return fail(d, TCPA_{n}_E_PARAMETERS);
    }}
    d->ready = 1;
    tcpa_{n}_reset(c);
    return TCPA_{n}_OK;
}}

void tcpa_{n}_reset(tcpa_{n} *c) {{
    Deployed *d = DEPLOYED(c);
    if (!d->ready) return;
    d->k = 0.0;
    d->code = TCPA_{n}_OK;
    d->inst.problems = 0;
    d->inst.problem = 0;
    d->inst.core.time = 0.0;
    tcpa_clock_start(&d->inst.core.samples, 0.0);
    model_restart(&d->inst);
    d->inst.mode = MODE_STEP;
}}

int tcpa_{n}_outputs(tcpa_{n} *c, const double *in, double *out) {{
    Deployed *d = DEPLOYED(c);
    Variables *v = VARS(&d->inst);
    double check = 0.0;
    if (!d->ready) return fail(d, TCPA_{n}_E_PARAMETERS);
    (void)in;
    {{
{chr(10).join(set_inputs)}
    }}
    model_outputs(&d->inst);
{chr(10).join(get_outputs)}
    /* x * 0 is 0 for a finite x, NaN otherwise (the FMU's check of its outputs) */
    return check == 0.0 ? TCPA_{n}_OK : fail(d, TCPA_{n}_E_OUTPUT);
}}

int tcpa_{n}_step(tcpa_{n} *c, const double *in, double *out) {{
    Deployed *d = DEPLOYED(c);
    const int code = tcpa_{n}_outputs(c, in, out);
    double t, h;
    if (code != TCPA_{n}_OK) return code;
    t = 0.0 + d->k * (h = sample_period(&d->inst)); /* t_k = t0 + k h, as the co-simulation's time_of */
    if (model_advance(&d->inst, t, h) != 0) return fail(d, TCPA_{n}_E_STEP);
    d->k += 1.0;
    d->inst.core.time = t + h;
    return TCPA_{n}_OK;
}}

const char *tcpa_{n}_message(const tcpa_{n} *c) {{
    const Deployed *d = (const Deployed *)(const void *)c->storage.bytes;
    if (d->inst.problem) return d->inst.problem;
    return MESSAGES[d->code >= 0 && d->code < (int)(sizeof(MESSAGES) / sizeof(MESSAGES[0])) ? d->code : 0];
}}
"""


def model_interface_header(name: str, interface, starts: dict[str, Any]) -> str:
    """``model_interface.h``: the FMU's generator's text with ``TCPA_FREESTANDING`` (the deployed layer)."""
    text = fmi2.interface_header(interface_of(interface, starts),
                                 feedthrough_outputs=defines_feedthrough_outputs(fmu_sources_dir() / name / MODEL_SOURCE))
    end = text.rindex("#endif")
    return (text[:end] + "/* a deployed package (tcpa_fmi.orchestration.deploy): the freestanding layer of runtime.h */\n"
            "#define TCPA_FREESTANDING\n\n" + text[end:])


def core_files() -> list[Path]:
    """The runtime's core and the models' common header: what a package shares with the FMU's ``sources/``."""
    return [*(RUNTIME_DIR / f for f in (*CORE_SOURCES, *CORE_HEADERS)), *(COMMON_DIR / f for f in COMMON_HEADERS)]


def readme(name: str, interface, starts: dict[str, Any], preset: str | Path, target: str,
           figures: str) -> str:
    """``README.md`` of the package."""
    from tcpa_fmi.orchestration.deploy.target import TARGETS

    table = interface.preset[1]
    try:
        sources = preset_sources(preset, table)
    except TcpaFmiError:
        sources = {}
    thesis = preset_sources(interface.preset[0], table)
    inputs = [v for v in interface.variables if v.causality == "input"]
    outputs = [v for v in interface.variables if v.causality == "output"]
    params = [v for v in interface.variables if v.causality == "parameter"]
    ts = sample_period_of(interface, starts)
    t = TARGETS[target]
    lines = [f"# tcpa_{name}: the deployed {name}", "",
             f"Generated by `tcpa-fmi deploy {preset} --fmu {name} --target {target}`.  One sample of "
             f"`tcpa_{name}_step` is Ts = {ts!r} s; it computes what the FMU's step at t_k computes, bit for bit "
             "with `-ffp-contract=off` (the same `model.c` and core, byte for byte).", "",
             "## Interface (`tcpa_" + name + ".h`)", "",
             "| | index | name | description |", "|---|---|---|---|",
             *[f"| in | {i} | {v.name} | {v.full_description} |" for i, v in enumerate(inputs)],
             *[f"| out | {i} | {v.name} | {v.full_description} |" for i, v in enumerate(outputs)], "",
             "Return codes: " + ", ".join(f"{i} {text}" for i, (_, text) in enumerate(ERROR_CODES)) + ". "
             f"A failure's static message: `tcpa_{name}_message` (the first problem's text as written in model.c, "
             "its values not formatted: nothing is formatted without a C library).", "",
             "## Parameters (baked in)", "", "| parameter | value | source |", "|---|---|---|",
             *[f"| {v.name} | {starts.get(v.name, v.start)!r} | "
               f"{sources.get(v.name) or thesis.get(v.name, '') or 'the FMU default'} |" for v in params], "",
             "## Build", "",
             "Hosted (any C99 compiler, the C library's `<math.h>`):", "",
             "```", "cc -std=c99 -ffp-contract=off -O2 -c DIR/*.c", "```", "",
             "Bare metal (no C library: `freestanding/` supplies the headers and `libc.c`; compile `libc.c` once per "
             "program):", "",
             "```", f"zig cc -target {t.zig_target or 'thumb-freestanding-eabihf'} {' '.join(t.cpu_flags)} -std=c99 "
             "-ffp-contract=off -O2 -ffunction-sections -fdata-sections -I DIR/freestanding -c DIR/*.c "
             "DIR/freestanding/libc.c", "```", "",
             f"Several packages in one program: compile each with `-DFMI2_FUNCTION_PREFIX={name}_` "
             "(`prefix.h` renames the core's and the model's external names).", "",
             "## Resources", "", figures or "Not cross-compiled (`--target host`).", ""]
    return "\n".join(lines)


def write_package(name: str, interface, starts: dict[str, Any], preset: str | Path, target: str, dest: Path,
                  figures: str = "") -> None:
    """Write the package of ``name`` into the (new, empty) folder ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(fmu_sources_dir() / name / MODEL_SOURCE, dest / MODEL_SOURCE)
    for path in core_files():
        shutil.copyfile(path, dest / path.name)
    (dest / "model_interface.h").write_text(model_interface_header(name, interface, starts), encoding="utf-8")
    header = dest / f"tcpa_{name}.h"
    header.write_text(interface_header(name, interface, starts, 8), encoding="utf-8")
    (dest / f"tcpa_{name}.c").write_text(interface_source(name, interface, starts), encoding="utf-8")
    header.write_text(interface_header(name, interface, starts, _probe_storage(dest, name)), encoding="utf-8")
    (dest / "freestanding").mkdir()
    for f in FREESTANDING_FILES:
        shutil.copyfile(FREESTANDING_DIR / f, dest / "freestanding" / f)
    (dest / "README.md").write_text(readme(name, interface, starts, preset, target, figures), encoding="utf-8")
    (dest / "parameters.toml").write_text(toml_table(interface.preset[1], starts), encoding="utf-8")


def deploy(preset: str | Path, target: str, out: str | Path, fmu: str | None = None,
           parameters: Mapping[str, Any] | None = None) -> Path:
    """Write the freestanding C99 package of one model into ``out``; cross-compile and inspect it for a Cortex-M.

    Parameters
    ----------
    preset : str or Path
        A preset written by ``tcpa-fmi design`` (its ``[design].fmu`` names the model) or a thesis preset name.
    target : {"host", "cortex-m4f", "cortex-m7"}
        ``host``: the package only; a Cortex-M: also built with zig for it, its sizes in the README.
    out : str or Path
        The package folder; must not exist or be empty.  Written whole or not at all.
    fmu : str, optional
        The model (one of :data:`DEPLOYABLE`); required with a thesis preset.
    parameters : mapping, optional
        Parameter values over the preset's (name -> value).

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    DeployError
        An unknown model, target or parameter, a model the target cannot run, or ``out`` not empty.
    DeployBuildError
        If the package fails to compile for the target.
    """
    from tcpa_fmi.orchestration.deploy.target import TARGETS, inspect_package

    if target not in TARGETS:
        raise DeployError(f"--target {target!r} is not one of {', '.join(TARGETS)}")
    name = model_of(preset, fmu)
    interface, starts = starts_of(name, preset, parameters)
    if name == "Reference" and starts.get("kind") == "multistep" and target != "host":
        raise DeployError(f"Reference kind = 'multistep': its levels {starts.get('levels')!r} are parsed with "
                          f"strtod, which a bare-metal package does not have; deploy it with --target host")
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise DeployError(f"-o {out}: exists and is not an empty folder (nothing written)")
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{out.name}.", dir=out.parent) as tmp:
        stage = Path(tmp) / "package"
        write_package(name, interface, starts, preset, target, stage)
        if target != "host":
            figures = inspect_package(stage, name, TARGETS[target])
            (stage / "README.md").write_text(readme(name, interface, starts, preset, target, figures),
                                             encoding="utf-8")
        if out.exists():
            out.rmdir()
        os.replace(stage, out)
    logger.info("deployed %s for %s into %s", name, target, out)
    return out
