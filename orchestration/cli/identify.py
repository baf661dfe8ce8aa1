"""``tcpa-fmi identify DATA.csv --order N``: a Hammerstein model and preset from pulse-response data."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console


def register(sub) -> None:
    p = sub.add_parser("identify", help="identify G(s) from a pulse-response CSV (time, v, y) and write a preset")
    p.add_argument("data", type=Path, help="CSV with columns time [s], v [V], y [%%]")
    p.add_argument("--order", type=int, required=True, choices=(1, 2, 3), help="order of G(s)")
    p.add_argument("--out", type=Path, help="preset file to write (default: DATA with suffix .preset.toml)")
    p.add_argument("--plot", type=Path, help="comparison figure (default: DATA with suffix .fit.png)")
    p.add_argument("--column", action="append", default=[], metavar="NAME=CSVCOLUMN",
                   help="read v or y from another column, e.g. v=reference.r y=plant.y (FMPy results)")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from orchestration.identification_run import identify_file
    from tcpa_fmi.identification.data import IdentificationDataError

    columns = {}
    for item in args.column:
        name, sep, column = item.partition("=")
        if not sep or name not in ("time", "v", "y"):
            raise IdentificationDataError(f"--column {item!r}: must be time=..., v=... or y=...")
        columns[name] = column
    preset = args.out or args.data.with_suffix(".preset.toml")
    plot = args.plot or args.data.with_suffix(".fit.png")
    result = identify_file(args.data, args.order, preset, plot, columns or None)
    p = result.identification.params
    coefficients = ", ".join(f"{k} = {getattr(p, k):.6g}" for k in ("a0", "a1", "a2", "b0", "b1", "b2"))
    console = Console()
    console.print(f"order {p.order}: {coefficients}")
    console.print(f"fit ratio {result.identification.fit_pct:.2f} %")
    console.print(f"preset {result.preset} (use with `tcpa-fmi build --preset` or `tcpa-fmi run --preset`)")
    console.print(f"figure {result.plot}")
    return 0
