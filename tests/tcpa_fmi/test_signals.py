"""Reference signals r(t) (SPEC 3)."""

from __future__ import annotations

import math

import pytest

from tcpa_fmi.errors import ParameterError
from tcpa_fmi.signals import ReferenceParams, parse_levels, reference_value

STEP = ReferenceParams(kind="step", offset=0.5, amplitude=3.0, start_time=1.0)
PULSE = ReferenceParams(kind="pulse", offset=1.0, amplitude=5.0, start_time=0.0, period=20.0, duty=0.5)
SINE = ReferenceParams(kind="sine", offset=4.0, amplitude=2.0, start_time=0.0, frequency=0.1)
COMPOSITE = ReferenceParams(kind="composite", offset=4.0, amplitude=1.0, frequency=0.1, amplitude2=1.0,
                            frequency2=0.025, start_time=0.0)
MULTI = ReferenceParams(kind="multistep", offset=0.0, levels="2 4 6 4 2", hold=15.0, start_time=0.0)
DELAYED_MULTI = ReferenceParams(kind="multistep", offset=-1.0, levels="2, 4", hold=5.0, start_time=3.0)


@pytest.mark.parametrize(
    "params, t, expected",
    [
        (STEP, 0.0, 0.5), (STEP, 0.999, 0.5), (STEP, 1.0, 3.5), (STEP, 100.0, 3.5),
        (PULSE, 0.0, 6.0), (PULSE, 9.999, 6.0), (PULSE, 10.0, 1.0), (PULSE, 19.999, 1.0),
        (PULSE, 20.0, 6.0), (PULSE, 35.0, 1.0),
        (SINE, 0.0, 4.0), (SINE, 2.5, 6.0), (SINE, 7.5, 2.0),
        (COMPOSITE, 2.5, 4.0 + 1.0 + math.sin(2 * math.pi * 0.025 * 2.5)),
        (COMPOSITE, 10.0, 4.0 + 1.0),
        (MULTI, 0.0, 2.0), (MULTI, 14.999, 2.0), (MULTI, 15.0, 4.0), (MULTI, 30.0, 6.0),
        (MULTI, 50.0, 4.0), (MULTI, 60.0, 2.0), (MULTI, 500.0, 2.0),
        (DELAYED_MULTI, 2.999, -1.0), (DELAYED_MULTI, 3.0, 2.0), (DELAYED_MULTI, 8.0, 4.0),
        (DELAYED_MULTI, 80.0, 4.0),
    ],
    ids=[
        "step-start", "step-just-before", "step-at-start_time", "step-late",
        "pulse-high-first", "pulse-end-of-high", "pulse-low-half", "pulse-end-of-low",
        "pulse-second-period-high", "pulse-second-low",
        "sine-zero", "sine-peak", "sine-trough",
        "composite-2.5s", "composite-10s",
        "multi-first", "multi-end-first", "multi-second", "multi-third",
        "multi-fourth", "multi-fifth", "multi-last-held",
        "delayed-multi-before-start", "delayed-multi-first", "delayed-multi-second", "delayed-multi-held",
    ],
)
def test_reference_value(params, t, expected):
    assert params.problems() == []
    assert reference_value(params, t) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    "params",
    [
        ReferenceParams(kind="step", offset=0.7, start_time=5.0),
        ReferenceParams(kind="pulse", offset=0.7, start_time=5.0),
        ReferenceParams(kind="sine", offset=0.7, start_time=5.0, phase=1.0),
        ReferenceParams(kind="composite", offset=0.7, start_time=5.0, amplitude2=1.0, frequency2=0.2),
        ReferenceParams(kind="multistep", offset=0.7, start_time=5.0),
    ],
    ids=["step", "pulse", "sine", "composite", "multistep"],
)
def test_every_kind_holds_offset_before_start_time(params):
    for t in (0.0, 2.5, 4.999):
        assert reference_value(params, t) == 0.7


def test_levels_passed_in_are_used():
    assert reference_value(MULTI, 16.0, parse_levels(MULTI.levels)) == 4.0
    assert parse_levels("1, 2 3") == (1.0, 2.0, 3.0)


@pytest.mark.parametrize(
    "params, name",
    [
        (ReferenceParams(kind="bogus"), "kind"),
        (ReferenceParams(kind="pulse", period=0.0), "period"),
        (ReferenceParams(kind="pulse", duty=1.0), "duty"),
        (ReferenceParams(kind="sine", frequency=-1.0), "frequency"),
        (ReferenceParams(kind="multistep", hold=0.0), "hold"),
        (ReferenceParams(kind="multistep", levels="2 x"), "levels"),
        (ReferenceParams(kind="multistep", levels=""), "levels"),
        (ReferenceParams(amplitude=math.nan), "amplitude"),
    ],
    ids=["kind", "period", "duty", "frequency", "hold", "levels-text", "levels-empty", "amplitude-nan"],
)
def test_invalid_parameters_are_named(params, name):
    problems = params.problems()
    assert problems and any(name in p for p in problems), problems
    with pytest.raises(ParameterError, match=name):
        params.validated()
