"""Declarative parameter bounds: each parameter's rule written once, one checker producing the problems.

A parameter class lists its rules as a tuple of :class:`Bound` (and, where a
rule involves several parameters, functions of the parameter object) and
gets ``problems()`` from :func:`bound_problems`, ``validated()`` from
:class:`Checked`.  The messages name the parameter and its value, in the
words the native flavor logs too:

- ``"<name> = <value> must be finite"`` (first, for every parameter; if any
  value is not finite, nothing else is checked);
- ``"<name> = <value> must be > 0<note>"`` / ``">= 0"`` for a range rule;
- ``"<name> = <value> must be a finite number > 0"`` in one pass for the
  classes that state both at once (``combined=True``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Literal, Sequence, Union

from tcpa_fmi.errors import ParameterError

Rule = Literal["> 0", ">= 0"]


@dataclass(frozen=True)
class Bound:
    """The rule of one parameter.

    Attributes
    ----------
    name : str
        Attribute of the parameter object.
    rule : {"> 0", ">= 0"} or None
        Range rule; None: only finite.
    note : str
        Text after the rule in the message (e.g. ``" (a stable model)"``).
    label : str or None
        Name in the message if not ``name`` (``lambda`` for the attribute ``lam``).
    allow_infinite : bool
        Accept +/-inf (a saturation limit), refuse only NaN.
    """

    name: str
    rule: Rule | None = None
    note: str = ""
    label: str | None = None
    allow_infinite: bool = False

    @property
    def shown(self) -> str:
        """The parameter's name in messages."""
        return self.label or self.name

    def defined(self, value: float) -> bool:
        """True if ``value`` passes the finiteness part of the rule."""
        return not math.isnan(value) if self.allow_infinite else math.isfinite(value)

    def holds(self, value: float) -> bool:
        """True if ``value`` passes the range part of the rule."""
        return self.rule is None or (value > 0 if self.rule == "> 0" else value >= 0)


@dataclass(frozen=True)
class Choice:
    """An Integer or String parameter that takes one of a few values, checked with the finiteness pass.

    Attributes
    ----------
    name : str
        Attribute of the parameter object.
    values : tuple
        The accepted values.
    text : str
        What the message says it must be (``"1, 2 or 3"``).
    """

    name: str
    values: tuple
    text: str

    def problem(self, obj: Any) -> list[str]:
        """The message if the value is not one of :attr:`values`."""
        value = getattr(obj, self.name)
        return [] if value in self.values else [f"{self.name} = {value!r} must be {self.text}"]


Check = Union[Bound, Choice, Callable[[Any], list[str]]]
"""A bound, a choice, or a function of the parameter object returning problems (a rule over several parameters)."""


def show(value: Any) -> str:
    """A parameter value as the messages print it: ``repr`` of the float (of the int for an Integer)."""
    return repr(value) if isinstance(value, int) and not isinstance(value, bool) else repr(float(value))


def bound_problems(obj: Any, checks: Sequence[Check], combined: bool = False,
                   finite: str = "finite") -> list[str]:
    """Problems of the parameter object ``obj`` against ``checks``, in their order.

    Parameters
    ----------
    obj : object
        Parameter dataclass; each bound's ``name`` is one of its attributes.
    checks : sequence of Bound or callable
        The rules.  The first pass checks the choices and the finiteness of each
        bound's name once, at its first bound; if it finds a problem, that is all.
        The second pass runs the range rules and the callables in sequence order
        (so a parameter may be listed early without a rule and again later with one).
    combined : bool
        One pass, ``"must be a finite number > 0"`` (no callables then).
    finite : str
        Wording of the finiteness requirement (``"finite"`` or ``"a finite number"``).
    """
    bounds = [c for i, c in enumerate(checks) if isinstance(c, Bound)
              and not any(isinstance(d, Bound) and d.name == c.name for d in checks[:i])]
    if combined:
        return [f"{b.shown} = {show(getattr(obj, b.name))} must be a finite number {b.rule}{b.note}"
                for b in bounds if not (b.defined(getattr(obj, b.name)) and b.holds(getattr(obj, b.name)))]
    found = []
    for check in checks:
        if isinstance(check, Choice):
            found += check.problem(obj)
        elif any(check is b for b in bounds) and not check.defined(getattr(obj, check.name)):
            found.append(f"{check.shown} = {show(getattr(obj, check.name))} must be {finite}")
    if found:
        return found
    for check in checks:
        if isinstance(check, Choice):
            continue
        if not isinstance(check, Bound):
            found += check(obj)
        elif not check.holds(getattr(obj, check.name)):
            found.append(f"{check.shown} = {show(getattr(obj, check.name))} must be {check.rule}{check.note}")
    return found


class Checked:
    """Mixin of the parameter dataclasses: ``validated()`` from ``problems()``."""

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        raise NotImplementedError

    def validated(self):
        """Return self, or raise :class:`~tcpa_fmi.errors.ParameterError` listing every problem."""
        found = self.problems()
        if found:
            raise ParameterError(found)
        return self
