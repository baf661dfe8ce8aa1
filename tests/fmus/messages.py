"""Messages of the two flavors compared by their text and the numbers in them as numbers.

Each language formats a float its own way (Python's ``repr``: ``0.0``, ``1e-05``; the native runtime's
shortest ``%.15g``..``%.17g``: ``0``, ``1e-05``), so a message is split into its words and its numbers:
the words must be the same, the numbers equal as floats (NaN equal to NaN).
"""

from __future__ import annotations

import math
import re

NUMBER = re.compile(r"(?<![\w.])[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf)(?![\w.])")


def split_numbers(message: str) -> tuple[str, tuple[float, ...]]:
    """The message with each number replaced by ``#``, and the numbers."""
    return NUMBER.sub("#", message), tuple(float(m.group()) for m in NUMBER.finditer(message))


def same_number(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def same_message(a: str, b: str) -> bool:
    """a and b name the same things with the same values."""
    (text_a, numbers_a), (text_b, numbers_b) = split_numbers(a), split_numbers(b)
    return (text_a == text_b and len(numbers_a) == len(numbers_b)
            and all(same_number(x, y) for x, y in zip(numbers_a, numbers_b)))


def assert_same_messages(logged: list[str], expected: list[str]) -> None:
    """Message for message, numbers compared as numbers."""
    assert len(logged) == len(expected), (logged, expected)
    for a, b in zip(logged, expected):
        assert same_message(a, b), (a, b)
