"""``tcpa-fmi identify DATA.csv --order N``: a Hammerstein model and preset from pulse-response data
(:func:`tcpa_fmi.orchestration.api.identify`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be >= 1")
    return value


def register(sub) -> None:
    p = sub.add_parser("identify", help="identify G(s) from a pulse-response CSV (time, v, y) and write a preset")
    p.add_argument("data", type=Path, help="CSV with columns time [s], v [V], y [%%]")
    p.add_argument("--order", type=int, required=True, choices=(1, 2, 3), help="order of G(s)")
    p.add_argument("--out", type=Path, help="preset file to write (default: DATA with suffix .preset.toml)")
    p.add_argument("--plot", type=Path, help="comparison figure (default: DATA with suffix .fit.png)")
    p.add_argument("--decimate", type=positive_int, default=None, metavar="N",
                   help="decimate the record by N before the N4SID step (default 10: 10 ms for 1 ms data)")
    p.add_argument("--column", action="append", default=[], metavar="NAME=CSVCOLUMN",
                   help="read v or y from another column, e.g. v=reference.r y=plant.y (FMPy results)")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    from tcpa_fmi.identification.data import IdentificationDataError
    from tcpa_fmi.orchestration import api

    columns = {}
    for item in args.column:
        name, sep, column = item.partition("=")
        if not sep:
            raise IdentificationDataError(f"--column {item!r}: must be time=..., v=... or y=...")
        columns[name] = column
    result = api.identify(args.data, args.order, out=args.out, plot=args.plot, columns=columns or None,
                          decimate=args.decimate)
    ident = result.identification
    p = ident.params
    coefficients = ", ".join(f"{k} = {getattr(p, k):.6g}" for k in ("a0", "a1", "a2", "b0", "b1", "b2"))
    console = Console(highlight=False, soft_wrap=True)
    console.print(f"order {p.order}: {coefficients}")
    console.print(f"method {ident.method} (N4SID decimation {ident.decimation})", markup=False)
    if ident.n4sid_problem:
        console.print(f"  N4SID model not used: {ident.n4sid_problem}", markup=False)
    console.print(f"fit ratio {result.identification.fit_pct:.2f} %")
    console.print(f"preset {result.preset} (use with `tcpa-fmi build --preset` or `tcpa-fmi run --preset`)")
    console.print(f"figure {result.plot}")
    return 0
