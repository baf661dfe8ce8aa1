"""``tcpa-fmi build`` (:func:`tcpa_fmi.orchestration.api.build`): build every FMU of ``fmus/`` into ``fmus/build/`` (an installed wheel: the user cache).

Native FMI 2.0 FMUs go to ``DEST``, native FMI 3.0 FMUs to ``DEST/fmi3``,
pythonfmu FMUs (FMI 2.0 only) to ``DEST/python``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from tcpa_fmi.locations import default_fmu_dir
from tcpa_fmi.orchestration.cli.options import add_flavor


def register(sub) -> None:
    p = sub.add_parser("build", help="build the FMUs (into fmus/build/ in a checkout, the user cache when installed)")
    p.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    p.add_argument("--dest", type=Path, default=default_fmu_dir(),
                   help="output folder (default: %(default)s; the native FMI 3.0 FMUs go to DEST/fmi3, "
                        "the pythonfmu flavor to DEST/python)")
    p.add_argument("--preset", help="preset name or .toml file whose tables override the thesis start values")
    add_flavor(p, allow_all=True)
    p.add_argument("--fmi", choices=["2", "3", "all"], default="all",
                   help="FMI version: 2.0, 3.0 (native flavor only) or both (default: %(default)s)")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.orchestration import api

    console = Console(stderr=True)
    with console.status("building FMUs"):
        api.build(args.names, flavor=args.flavor, fmi=(2, 3) if args.fmi == "all" else (int(args.fmi),),
                  dest=args.dest, preset=args.preset, on_built=lambda path: console.print(f"built {path}"))
    return 0
