"""Read the docstrings' plain-text notation as text, not as reStructuredText markup.

The docstrings write formulas as plain text (``|r - y|`` for a magnitude, an equation block after
``At each sample:``), which reads well in ``help()`` and in an editor.  In reStructuredText ``|r - y|``
is a substitution reference and an indented block after a plain paragraph a block quote.  Before numpydoc
parses a docstring, this extension

- escapes every ``|`` outside inline literals, literal blocks, doctests and grid tables, and
- turns a paragraph's closing ``:`` into ``::`` when an indented block follows it, so that the block is
  shown as written (a literal block).
"""

from __future__ import annotations

import re

_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape_bars(line: str) -> str:
    parts = _LITERAL.split(line)
    return "".join(part if i % 2 else part.replace("|", r"\|") for i, part in enumerate(parts))


def plain_text(lines: list[str]) -> list[str]:
    """The docstring ``lines`` with the plain-text notation made literal (see the module docstring)."""
    out = list(lines)
    for i, line in enumerate(out):
        stripped = line.rstrip()
        if not stripped.endswith(":") or stripped.endswith("::") or stripped.lstrip().startswith((":", "..")):
            continue
        following = next((j for j in range(i + 1, len(out)) if out[j].strip()), None)
        if following is not None and following > i + 1 and _indent(out[following]) > _indent(line):
            out[i] = stripped + ":"
    literal_indent: int | None = None
    in_doctest = False
    for i, line in enumerate(out):
        if not line.strip():
            in_doctest = False
            continue
        if literal_indent is not None:
            if _indent(line) > literal_indent:
                continue
            literal_indent = None
        stripped = line.strip()
        if stripped.startswith(">>>"):
            in_doctest = True
        if in_doctest or stripped.startswith(("+-", "+=")) or (stripped.startswith("|") and stripped.endswith("|")):
            continue
        out[i] = _escape_bars(line)
        if line.rstrip().endswith("::"):
            literal_indent = _indent(line)
    return out


def _process(app, what, name, obj, options, lines: list[str]) -> None:
    lines[:] = plain_text(lines)


def setup(app):
    app.connect("autodoc-process-docstring", _process, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
