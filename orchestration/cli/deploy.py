"""``tcpa-fmi deploy``: one model as a freestanding C99 package for a microcontroller (see
:mod:`tcpa_fmi.orchestration.deploy`)."""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from tcpa_fmi.errors import TcpaFmiError
from tcpa_fmi.orchestration.deploy import DEPLOYABLE, TARGETS, DeployError, deploy


def register(sub) -> None:
    p = sub.add_parser("deploy", help="a freestanding C99 package of one model for a microcontroller")
    p.add_argument("preset", help="a preset written by `tcpa-fmi design` (it names its FMU), or a thesis preset "
                                  "with --fmu")
    p.add_argument("--fmu", choices=None, metavar="NAME", help=f"the model: one of {', '.join(DEPLOYABLE)}")
    p.add_argument("--target", choices=tuple(TARGETS), required=True,
                   help="host: the package only; cortex-m4f / cortex-m7: also cross-compiled and inspected")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter over the preset's (TOML value: 80.0, true, 'step'); repeatable")
    p.add_argument("-o", "--out", type=Path, required=True, help="the package folder (new or empty)")
    p.set_defaults(execute=execute)


def parameter_values(sets: list[str]) -> dict:
    """``NAME=VALUE`` options as values (VALUE read as TOML, else as a string)."""
    values = {}
    for item in sets:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise DeployError(f"--set {item!r}: expected NAME=VALUE")
        try:
            values[name] = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            values[name] = text
    return values


def execute(args: argparse.Namespace) -> int:
    try:
        out = deploy(args.preset, args.target, args.out, fmu=args.fmu, parameters=parameter_values(args.sets))
    except TcpaFmiError as exc:
        print(f"tcpa-fmi: error: {exc}", file=sys.stderr)
        return exc.exit_code
    print(f"deployed into {out}")
    readme = (out / "README.md").read_text(encoding="utf-8")
    print(readme[readme.index("## Resources"):].strip())
    return 0
