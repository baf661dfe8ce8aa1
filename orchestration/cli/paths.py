"""Where the FMU sources, the built FMUs and the results live by default.

The FMU locations are decided once, in :mod:`tcpa_fmi.locations` (a source checkout keeps
``fmus/build``; an installed wheel uses the per-user cache; ``$TCPA_FMI_FMU_DIR`` overrides both).
"""

from __future__ import annotations

from pathlib import Path

from tcpa_fmi.locations import default_fmu_dir, fmu_sources_dir

__all__ = ["RESULTS", "FLAVOR_HELP", "default_fmu_dir", "fmu_sources_dir", "add_flavor", "add_fmu_dir", "flavors_of",
           "fmu_folder"]

RESULTS = Path("results")

FLAVOR_HELP = "FMU flavor: native C (FMUs in --fmu-dir) or pythonfmu (in --fmu-dir/python)"


def add_flavor(parser, allow_all: bool = False) -> None:
    """Add ``--flavor`` (native | python, or also all) to a subcommand's parser."""
    choices = ["native", "python", "all"] if allow_all else ["native", "python"]
    parser.add_argument("--flavor", choices=choices, default="all" if allow_all else "native",
                        help=FLAVOR_HELP + " (default: %(default)s)")


def add_fmu_dir(parser, help: str = "built FMUs") -> None:
    """Add ``--fmu-dir`` (default: :func:`tcpa_fmi.locations.default_fmu_dir`) to a subcommand's parser."""
    parser.add_argument("--fmu-dir", type=Path, default=default_fmu_dir(),
                        help=f"{help} (default: %(default)s; or set $TCPA_FMI_FMU_DIR)")


def flavors_of(args) -> list[str]:
    """The flavors a command acts on."""
    return ["native", "python"] if args.flavor == "all" else [args.flavor]


def fmu_folder(args, flavor: str | None = None) -> Path:
    """Folder of the built FMUs of ``flavor`` (default: the command's) under ``--fmu-dir``."""
    from tcpa_fmi.fmu.build import flavor_dir

    return flavor_dir(args.fmu_dir, flavor or args.flavor)


def __getattr__(name: str) -> Path:
    """``FMU_BUILD`` and ``FMU_SOURCES``, the constants this module had, as their functions' values now."""
    if name == "FMU_BUILD":
        return default_fmu_dir()
    if name == "FMU_SOURCES":
        return fmu_sources_dir()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
