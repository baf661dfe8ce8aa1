"""Input saturation and the inverse Joule compensator shared by the single-TCPA controllers."""

from __future__ import annotations

import math


def saturate(u_c: float, u_min: float, u_max: float) -> float:
    """Clamp the computed control signal ``u_c`` to [u_min, u_max] (eq. 14)."""
    return u_max if u_c > u_max else (u_min if u_c < u_min else u_c)


def voltage_from_power(u: float) -> float:
    """Inverse compensator v = sqrt(u) [V] for a squared-voltage signal ``u`` >= 0 [V^2] (eq. 13)."""
    return math.sqrt(u)
