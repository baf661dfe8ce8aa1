"""``tcpa-fmi`` command line: each subcommand module registers its own parser.

A subcommand parses its options, calls its function of :mod:`tcpa_fmi.orchestration.api` and prints what
that returns; every check and all the work are the API's.  An error reaching :func:`main` is a
:class:`tcpa_fmi.errors.TcpaFmiError`: its message is printed (no traceback) and its ``exit_code``
returned.  The design-mismatch warnings the API logs are printed as ``warning: ...``.
"""

from __future__ import annotations

import argparse
import logging
import sys
from contextlib import contextmanager
from typing import Iterator

from tcpa_fmi.errors import EXIT_BAD_INPUT, EXIT_FAILED, TcpaFmiError
from tcpa_fmi.orchestration.cli import (build, design, export_fmu, export_ssp, identify, listing, reproduce, run,
                                        sweep, validate)
from tcpa_fmi.orchestration.cli import deploy
from tcpa_fmi.orchestration.cli import pil

SUBCOMMANDS = (
    build,
    listing,
    run,
    reproduce,
    identify,
    validate,
    export_ssp,
    export_fmu,
    sweep,
    deploy,
    pil,
    design,
)
"""The subcommand modules, each with ``register(subparsers)``; their order is that of ``tcpa-fmi --help``."""

EXIT_OK = 0
__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_OK", "SUBCOMMANDS", "main", "make_parser"]


def make_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand."""
    parser = argparse.ArgumentParser(prog="tcpa-fmi", description=__doc__.split("\n")[0] if __doc__ else None)
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


class _WarningPrinter(logging.Handler):
    """Prints the API's design-mismatch warnings on stderr as ``warning: TEXT``."""

    def emit(self, record: logging.LogRecord) -> None:
        from rich.console import Console

        Console(stderr=True).print(f"[yellow]warning[/yellow]: {record.getMessage()}", highlight=False, soft_wrap=True)


@contextmanager
def _printing_mismatch_warnings() -> Iterator[None]:
    """While the block runs, the API's design-mismatch warnings are printed (and not logged again)."""
    from tcpa_fmi.orchestration.api import MISMATCH_LOGGER

    mismatch = logging.getLogger(MISMATCH_LOGGER)
    printer = _WarningPrinter()
    mismatch.addHandler(printer)
    propagate, mismatch.propagate = mismatch.propagate, False
    try:
        yield
    finally:
        mismatch.removeHandler(printer)
        mismatch.propagate = propagate


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tcpa-fmi`` console script; returns the exit code."""
    parser = make_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        with _printing_mismatch_warnings():
            return args.execute(args)
    except TcpaFmiError as exc:
        kind = "error" if exc.exit_code == EXIT_BAD_INPUT else "failed"
        print(f"tcpa-fmi: {kind}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("tcpa-fmi: interrupted; complete result files are kept, none is half-written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
