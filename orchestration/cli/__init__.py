"""``tcpa-fmi`` command line: each subcommand module registers its own parser."""

from __future__ import annotations

import argparse
import logging
import sys

from tcpa_fmi.orchestration.cli import build, design, export_fmu, export_ssp, identify, listing, reproduce, run, sweep, validate
from tcpa_fmi.orchestration.errors import MissingFmuError, ScenarioError, SimulationError
from tcpa_fmi.errors import ParameterError, PresetError
from tcpa_fmi.identification.data import IdentificationDataError
from tcpa_fmi.identification.errors import IdentificationError

SUBCOMMANDS = (build, listing, run, reproduce, identify, validate, export_ssp, export_fmu, sweep, design)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def make_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand."""
    parser = argparse.ArgumentParser(prog="tcpa-fmi", description=__doc__.split("\n")[0] if __doc__ else None)
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tcpa-fmi`` console script; returns the exit code."""
    parser = make_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.execute(args)
    except (ScenarioError, PresetError, ParameterError, MissingFmuError, IdentificationDataError,
            IdentificationError) as exc:
        print(f"tcpa-fmi: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as exc:
        print(f"tcpa-fmi: simulation failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("tcpa-fmi: interrupted; complete result files are kept, none is half-written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
