"""What a sweep varies and the values each sample takes.

A ``--vary`` option names a parameter and its distribution::

    plant.b0=pct:20          uniform within +/- 20 % of the value the case would use
    plant.a0=uniform:700,900 uniform on [700, 900]
    controller.Kp=normal:80,8  normal with mean 80 and standard deviation 8

Sample ``i`` of a sweep with seed ``S`` draws from ``numpy.random.default_rng(s_i)``
where ``s_i`` is a 64-bit integer taken from ``SeedSequence(S, spawn_key=(i,))``,
the ``i``-th child of ``SeedSequence(S).spawn``.  A sample therefore depends on
(S, i) and nothing else: not on the number of workers, the batching, or which
samples ran before it; ``s_i`` is the ``seed`` column of ``samples.csv`` and
reproduces the sample on its own.  The parameters are drawn in ``--vary`` order.

Every case of the sweep runs with the same draws: a ``pct`` draw is a factor
applied to each case's own value (a case that sets ``Ki = 1600`` gets
``1600 * factor``), ``uniform`` and ``normal`` draws are values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcpa_fmi.orchestration.errors import ScenarioError

DISTRIBUTIONS = ("pct", "uniform", "normal")


class SweepOptionError(ScenarioError):
    """A sweep option is malformed or does not fit the scenario; the message names the option and value."""

    def __init__(self, option: str, value: Any, reason: str):
        self.path, self.field, self.value, self.reason = option, option, value, reason
        ValueError.__init__(self, f"{option} {value}: {reason}")


@dataclass(frozen=True)
class Vary:
    """One varied parameter: ``target`` (``"component.parameter"``) drawn from ``kind`` with ``args``.

    Attributes
    ----------
    text : str
        The option as given, ``"plant.b0=pct:20"``.
    target : str
        ``"component.parameter"``.
    kind : str
        ``"pct"``, ``"uniform"`` or ``"normal"``.
    args : tuple of float
        ``(P,)`` [%], ``(LO, HI)`` or ``(MEAN, SD)``, in the parameter's unit.
    """

    text: str
    target: str
    kind: str
    args: tuple[float, ...]

    @property
    def component(self) -> str:
        return self.target.split(".")[0]

    @property
    def parameter(self) -> str:
        return self.target.split(".")[1]

    def draw(self, rng: np.random.Generator) -> float:
        """One draw: the factor 1 + u (pct) or the value (uniform, normal)."""
        if self.kind == "pct":
            p = self.args[0] / 100.0
            return float(1.0 + rng.uniform(-p, p))
        if self.kind == "uniform":
            return float(rng.uniform(*self.args))
        return float(rng.normal(*self.args))

    def value(self, drawn: float, nominal: float | None) -> float:
        """The parameter value of a case from a draw and the value the case would use."""
        return drawn * nominal if self.kind == "pct" else drawn


def parse_vary(text: str) -> Vary:
    """Parse ``COMPONENT.PARAM=DIST`` with DIST ``pct:P``, ``uniform:LO,HI`` or ``normal:MEAN,SD``.

    Raises
    ------
    SweepOptionError
        Naming ``--vary`` and the option's text.
    """
    def bad(reason: str) -> SweepOptionError:
        return SweepOptionError("--vary", text, reason)

    target, sep, dist = text.partition("=")
    if not sep or target.count(".") != 1 or not all(target.split(".")):
        raise bad("must be COMPONENT.PARAM=DIST, e.g. plant.b0=pct:20")
    kind, sep, raw = dist.partition(":")
    if kind not in DISTRIBUTIONS or not sep:
        raise bad(f"DIST must be pct:P, uniform:LO,HI or normal:MEAN,SD, not {dist!r}")
    try:
        args = tuple(float(x) for x in raw.split(","))
    except ValueError:
        raise bad(f"{kind} takes numbers, got {raw!r}") from None
    if not all(math.isfinite(a) for a in args):
        raise bad(f"{kind} takes finite numbers, got {raw!r}")
    expected = {"pct": 1, "uniform": 2, "normal": 2}[kind]
    if len(args) != expected:
        raise bad(f"{kind} takes {'P' if kind == 'pct' else 'two numbers'}, got {raw!r}")
    if kind == "pct" and not args[0] > 0:
        raise bad(f"P must be > 0 %, got {raw!r}")
    if kind == "uniform" and not args[0] < args[1]:
        raise bad(f"needs LO < HI, got {raw!r}")
    if kind == "normal" and not args[1] > 0:
        raise bad(f"needs SD > 0, got {raw!r}")
    return Vary(text, target, kind, args)


def parse_varies(texts: list[str]) -> tuple[Vary, ...]:
    """Parse every ``--vary``; a parameter varied twice is an error."""
    varies = tuple(parse_vary(t) for t in texts)
    if not varies:
        raise SweepOptionError("--vary", "(none)", "give at least one --vary COMPONENT.PARAM=DIST")
    seen: dict[str, str] = {}
    for v in varies:
        if v.target in seen:
            raise SweepOptionError("--vary", v.text, f"{v.target} is already varied by {seen[v.target]!r}")
        seen[v.target] = v.text
    return varies


@dataclass(frozen=True)
class Sample:
    """Sample ``index``: its own ``seed`` and one draw per varied parameter (in ``--vary`` order)."""

    index: int
    seed: int
    draws: tuple[float, ...]


def sample_seed(seed: int, index: int) -> int:
    """The 64-bit seed of sample ``index``: from the ``index``-th child of ``SeedSequence(seed)``."""
    child = np.random.SeedSequence(seed, spawn_key=(index,))
    return int(child.generate_state(1, np.uint64)[0])


def draw_samples(varies: tuple[Vary, ...], seed: int, indices: range) -> tuple[np.ndarray, np.ndarray]:
    """Samples ``indices`` of a sweep with ``seed`` as arrays: each sample's own seed (uint64, (n,)) and its
    draws (float64, (n, varies), in ``--vary`` order); the same (seed, index) always gives the same draws."""
    seeds = np.empty(len(indices), dtype=np.uint64)
    draws = np.empty((len(indices), len(varies)))
    for row, index in enumerate(indices):
        own = sample_seed(seed, index)
        rng = np.random.default_rng(own)
        seeds[row] = own
        draws[row] = [v.draw(rng) for v in varies]
    return seeds, draws


def draw_sample(varies: tuple[Vary, ...], seed: int, index: int) -> Sample:
    """Sample ``index`` of a sweep with ``seed`` (:func:`draw_samples` of one)."""
    seeds, draws = draw_samples(varies, seed, range(index, index + 1))
    return Sample(index, int(seeds[0]), tuple(draws[0].tolist()))


def case_values(varies: tuple[Vary, ...], sample: Sample, nominal: dict[str, float | None]) -> dict[str, float]:
    """``target -> value`` of one case for one sample, given the case's ``nominal`` values."""
    return {v.target: v.value(d, nominal.get(v.target)) for v, d in zip(varies, sample.draws)}
