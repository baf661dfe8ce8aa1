"""Proportional control of the antagonistic actuator (SPEC 2.5; thesis eq. 40).

At each sample:

    u_c = Kp (r - y)                               computed control signal [V]
    u   = sat(u_c) in [-v_max, v_max]              antagonistic pair
          sat(u_c) in [0, v_max]                   single actuator (antagonistic = false)
    v1  = clamp(u, 0, v_max),  v2 = clamp(-u, 0, v_max)      split of eq. 40 (v_min = -v_max)

so u = v1 - v2 always; with ``antagonistic = false`` the negative side is cut
off and v2 = 0, which is the single-actuator comparison of Figs. 47 and 49.
Memoryless: the outputs depend on r and y of the current sample only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from tcpa_fmi.bounds import Bound, Checked
from tcpa_fmi.controllers.saturation import saturate


@dataclass(frozen=True)
class AntagonisticPParams(Checked):
    """Parameters of the antagonistic P controller.

    Attributes
    ----------
    Kp : float
        Proportional gain [V/%], >= 0.
    v_max : float
        Voltage limit of each element [V], > 0 (eq. 40: v_max = -v_min = 10 V).
    antagonistic : bool
        Drive both elements; false = single actuator (v2 = 0).
    """

    Kp: float = 40.0
    v_max: float = 10.0
    antagonistic: bool = True

    bounds = (Bound("Kp", ">= 0", together=True), Bound("v_max", "> 0", together=True))


class SplitOutput(NamedTuple):
    """Controller outputs of one sample [V]."""

    u: float
    """Saturated control signal, u = v1 - v2."""
    v1: float
    """Voltage of element 1 (contracts y), in [0, v_max]."""
    v2: float
    """Voltage of element 2 (extends y), in [0, v_max]."""


def split(u_c: float, v_max: float, antagonistic: bool = True) -> SplitOutput:
    """Saturate ``u_c`` [V] and split it onto the two elements (eq. 40).

    Parameters
    ----------
    u_c : float
        Computed control signal [V].
    v_max : float
        Voltage limit of each element [V], > 0.
    antagonistic : bool
        False drives element 1 only (v2 = 0, u in [0, v_max]).
    """
    u = saturate(u_c, -v_max if antagonistic else 0.0, v_max)
    return SplitOutput(u, u if u > 0.0 else 0.0, -u if u < 0.0 else 0.0)


def antagonistic_p_output(params: AntagonisticPParams, r: float, y: float) -> SplitOutput:
    """Outputs at the current sample for reference ``r`` and measured displacement ``y`` [%]."""
    return split(params.Kp * (r - y), params.v_max, params.antagonistic)
