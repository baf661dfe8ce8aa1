"""The ``tcpa-fmi`` parser for sphinx-argparse, its help texts read as plain text.

sphinx-argparse reads each help text as reStructuredText, where the help's plain-text notation
(``peak |S|``) is markup; :func:`parser` escapes it as :mod:`plain_docstrings` does for the docstrings.
"""

from __future__ import annotations

import argparse

from plain_docstrings import plain_text


def _escape(parser: argparse.ArgumentParser) -> None:
    for name in ("description", "epilog"):
        text = getattr(parser, name)
        if text:
            setattr(parser, name, "\n".join(plain_text(text.splitlines())))
    for action in parser._actions:
        if action.help and action.help is not argparse.SUPPRESS:
            action.help = "\n".join(plain_text(action.help.splitlines()))
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                if choice.help:
                    choice.help = "\n".join(plain_text(choice.help.splitlines()))
            for sub in action.choices.values():
                _escape(sub)


def parser() -> argparse.ArgumentParser:
    """``tcpa-fmi``'s parser (:func:`tcpa_fmi.orchestration.cli.make_parser`) with its help texts escaped."""
    from tcpa_fmi.orchestration.cli import make_parser

    made = make_parser()
    _escape(made)
    return made
