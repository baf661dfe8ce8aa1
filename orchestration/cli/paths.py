"""Where the FMU sources, the built FMUs and the results live by default."""

from __future__ import annotations

from pathlib import Path

import orchestration

REPO = Path(orchestration.__file__).resolve().parents[1]
FMU_SOURCES = REPO / "fmus"
FMU_BUILD = FMU_SOURCES / "build"
RESULTS = Path("results")

FLAVOR_HELP = "FMU flavor: native C (FMUs in --fmu-dir) or pythonfmu (in --fmu-dir/python)"


def add_flavor(parser, allow_all: bool = False) -> None:
    """Add ``--flavor`` (native | python, or also all) to a subcommand's parser."""
    choices = ["native", "python", "all"] if allow_all else ["native", "python"]
    parser.add_argument("--flavor", choices=choices, default="all" if allow_all else "native",
                        help=FLAVOR_HELP + " (default: %(default)s)")


def flavors_of(args) -> list[str]:
    """The flavors a command acts on."""
    return ["native", "python"] if args.flavor == "all" else [args.flavor]


def fmu_folder(args, flavor: str | None = None) -> Path:
    """Folder of the built FMUs of ``flavor`` (default: the command's) under ``--fmu-dir``."""
    from tcpa_fmi.fmu.build import flavor_dir

    return flavor_dir(args.fmu_dir, flavor or args.flavor)
