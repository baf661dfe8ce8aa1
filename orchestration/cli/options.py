"""Options several ``tcpa-fmi`` commands share, and their parsing into what the API functions take."""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from tcpa_fmi.locations import default_fmu_dir
from tcpa_fmi.orchestration.errors import ScenarioError

FLAVOR_HELP = "FMU flavor: native C (FMUs in --fmu-dir) or pythonfmu (in --fmu-dir/python)"


def add_flavor(parser: argparse.ArgumentParser, allow_all: bool = False) -> None:
    """Add ``--flavor`` (native | python, or also all) to a subcommand's parser."""
    choices = ["native", "python", "all"] if allow_all else ["native", "python"]
    parser.add_argument("--flavor", choices=choices, default="all" if allow_all else "native",
                        help=FLAVOR_HELP + " (default: %(default)s)")


def add_fmu_dir(parser: argparse.ArgumentParser, help: str = "built FMUs") -> None:
    """Add ``--fmu-dir`` (default: :func:`tcpa_fmi.locations.default_fmu_dir`) to a subcommand's parser."""
    parser.add_argument("--fmu-dir", type=Path, default=default_fmu_dir(),
                        help=f"{help} (default: %(default)s; or set $TCPA_FMI_FMU_DIR)")


def add_presets_and_sets(parser: argparse.ArgumentParser) -> None:
    """``--set`` and ``--preset`` (``run``, ``sweep``, ``export-fmu``, ``export-ssp``)."""
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="COMPONENT.PARAM=VALUE",
                        help="override a parameter of every case, over presets and case settings (repeatable)")
    parser.add_argument("--preset", dest="presets", action="append", default=[], metavar="[COMPONENT=]PRESET",
                        help="take a component's start values from a preset name or .toml (default component: "
                             "plant); a case's own settings (e.g. anti_windup) still apply over it")


def parse_override(text: str) -> tuple[str, Any]:
    """``"controller.Kp=40"`` -> ``("controller.Kp", 40.0)``; values are TOML literals or bare strings.

    Raises
    ------
    ScenarioError
        If ``text`` is not ``COMPONENT.PARAM=VALUE``.
    """
    key, sep, raw = text.partition("=")
    if not sep or key.count(".") != 1 or not raw:
        raise ScenarioError("--set", "--set", text, "must be COMPONENT.PARAM=VALUE")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, float(value) if isinstance(value, int) and not isinstance(value, bool) else value


def parse_presets(items: list[str]) -> dict[str, str]:
    """``["plant=my.toml"]`` or ``["my.toml"]`` -> {component: preset}."""
    out = {}
    for item in items:
        component, sep, preset = item.partition("=")
        out[component if sep else "plant"] = preset if sep else item
    return out


def sets_and_presets(args: argparse.Namespace) -> dict[str, Any]:
    """``set=`` and ``presets=`` keyword arguments of an API function from ``--set`` and ``--preset``."""
    return {"set": dict(parse_override(o) for o in args.overrides), "presets": parse_presets(args.presets)}
