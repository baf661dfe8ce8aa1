"""Declarative parameter bounds: each parameter's rule written once, one checker producing the problems.

A parameter dataclass derives from :class:`Checked` and names its rules,
``bounds``: a tuple of :class:`Bound` and :class:`Choice` (and, where a rule
involves several parameters, functions of the parameter object returning
problems).  ``problems()`` (:func:`bound_problems`) and ``validated()`` come
from :class:`Checked`.  The messages name the parameter and its value, in the
words the native flavor logs too:

- first pass: ``"<name> = <value> must be finite"`` for every bound, ``"<name>
  = <value> must be a finite number > 0"`` for a bound stating both at once
  (``together``), ``"<name> = <value> must be <text>"`` for a choice; if this
  finds anything, nothing else is checked;
- second pass, in order: ``"<name> = <value> must be > 0<note>"`` / ``">=
  0"`` for a range rule, and the functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Literal, Sequence, Union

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
    together : bool
        Check finiteness and the rule in the first pass, as "must be a finite number <rule>".
    finite : str
        Wording of the finiteness requirement (``"finite"``, or ``"a finite number"``).
    """

    name: str
    rule: Rule | None = None
    note: str = ""
    label: str | None = None
    allow_infinite: bool = False
    together: bool = False
    finite: str = "finite"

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

    def range_problems(self, obj: Any) -> list[str]:
        """The message if the parameter of ``obj`` breaks the range rule (second pass)."""
        value = getattr(obj, self.name)
        return [] if self.holds(value) else [f"{self.shown} = {show(value)} must be {self.rule}{self.note}"]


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


def bound_problems(obj: Any, checks: Sequence[Check]) -> list[str]:
    """Problems of the parameter object ``obj`` against ``checks``, in their order.

    Parameters
    ----------
    obj : object
        Parameter dataclass; each bound's ``name`` is one of its attributes.
    checks : sequence of Bound, Choice or callable
        The rules (see the module docstring).  The first pass takes each bound's
        name once, at its first bound, so a parameter may be listed early without
        a rule (its place in the first pass) and again later with one (its place
        in the second).
    """
    bounds = [c for i, c in enumerate(checks) if isinstance(c, Bound)
              and not any(isinstance(d, Bound) and d.name == c.name for d in checks[:i])]
    found = []
    for check in checks:
        if isinstance(check, Choice):
            found += check.problem(obj)
        elif not any(check is b for b in bounds):
            continue
        elif check.together and not (check.defined(value := getattr(obj, check.name)) and check.holds(value)):
            found.append(f"{check.shown} = {show(value)} must be a finite number {check.rule}{check.note}")
        elif not check.defined(value := getattr(obj, check.name)):
            found.append(f"{check.shown} = {show(value)} must be {check.finite}")
    if found:
        return found
    for check in checks:
        if isinstance(check, Bound):
            found += [] if check.together else check.range_problems(obj)
        elif not isinstance(check, Choice):
            found += check(obj)
    return found


def greater(high: str, low: str) -> Callable[[Any], list[str]]:
    """The check that the parameter ``high`` is greater than ``low`` (a pair of saturation limits)."""
    def check(p: Any) -> list[str]:
        a, b = getattr(p, high), getattr(p, low)
        return [] if a > b else [f"{high} = {show(a)} must be greater than {low} = {show(b)}"]

    return check


class Checked:
    """Base of the parameter dataclasses: ``problems()`` from the class's ``bounds``, ``validated()`` from it."""

    bounds: ClassVar[tuple[Check, ...]] = ()
    """The rules of the class's parameters (see :func:`bound_problems`)."""

    def problems(self) -> list[str]:
        """Invalid values, one message each naming the parameter (empty if valid)."""
        return bound_problems(self, self.bounds)

    def validated(self):
        """Return self, or raise :class:`~tcpa_fmi.errors.ParameterError` listing every problem."""
        found = self.problems()
        if found:
            raise ParameterError(found)
        return self
