"""The thesis's design statements, checked against a design of a thesis plant (the report's design claims).

- 4.2.3: the poles (-10.5 +/- 10.5i)/sqrt(2), -10.5 on b0/(s^2 + a1 s + a0) of ``ch4_2`` give
  Kp = 81.010, KI = 362.84, KD = 4.0305 (SPEC 2.6; the thesis prints Kp = 81.001, a digit slip);
- 3.3.2: Kp = 25, T_I = 12.5 s (the gains preset ``ch3_3`` carries) "by pole placement" on ``ch3_3_standing``:
  with the plant b/(s + a) they give the closed-loop polynomial s^2 + (a + b Kp) s + b Ki = s^2 + 2.4054 s + 0.18124;
- 3.4: the 10-90 % rise time of F = 1/(lambda s + 1)^3 is 4.22 lambda (lambda = 0.5 s: 2.11 s), and
  lambda = 0.5 s keeps u of the 6 mm step within the saturation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tcpa_fmi.orchestration.controller_design.methods import ControllerDesign, Targets, design_controller
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.presets import load_preset
from tcpa_fmi.synthesis import pole_placement
from tcpa_fmi.synthesis.imc import rise_time_factor


@dataclass(frozen=True)
class DesignClaim:
    """A thesis statement about a design, with the value the software computes."""

    thesis: str
    measured: str
    agrees: bool


THESIS_DOB_POLYNOMIAL = (1.0, 2.4054, 0.18124)
"""s^2 + 2.4054 s + 0.18124: the closed loop of section 3.3.2's PI (Kp = 25, Ki = 2 1/s) on 0.09062/(s + 0.1399)."""


def dob_polynomial_claim(a: float, b: float, kp: float, ki: float) -> DesignClaim:
    """Section 3.3.2's gains on b/(s + a) against the thesis's closed-loop polynomial :data:`THESIS_DOB_POLYNOMIAL`.

    Parameters
    ----------
    a : float
        Pole of the plant b/(s + a) [1/s].
    b : float
        Gain of the plant [%/(V^2 s)].
    kp, ki : float
        The PI's gains [V^2/%], [V^2/(% s)].
    """
    c1, c0 = a + b * kp, b * ki
    poles = sorted((-c1 + sign * math.sqrt(c1 * c1 - 4 * c0)) / 2 for sign in (1, -1)) if c1 * c1 >= 4 * c0 else []
    return DesignClaim(
        "3.3.2: Kp = 25, T_I = 12.5 s (Ki = 2 1/s) by pole placement on 0.09062/(s + 0.1399): closed loop "
        "s^2 + 2.4054 s + 0.18124",
        f"Kp = {kp:.6g}, Ki = {ki:.6g} on {b:.6g}/(s + {a:.6g}) give s^2 + {c1:.5g} s + {c0:.5g}"
        + (f" (poles {poles[0]:.5g}, {poles[1]:.5g})" if poles else ""),
        round(c1, 4) == THESIS_DOB_POLYNOMIAL[1] and round(c0, 5) == THESIS_DOB_POLYNOMIAL[2])


def thesis_claims(design: ControllerDesign) -> list[DesignClaim]:
    """The claims that apply to ``design`` (empty unless its plant is the thesis plant of a statement)."""
    source, kind = design.plant.source, design.kind
    claims = []
    if kind == "pid2dof" and source == "ch4_2":
        g = pole_placement.pid_gains(pole_placement.OpenLoopModel(), pole_placement.THESIS_POLES)
        got = (round(g.Kp, 3), round(g.Ki, 2), round(g.Kd, 4))
        claims.append(DesignClaim("4.2.3: poles (-10.5 +/- 10.5i)/sqrt(2), -10.5 give Kp = 81.010, KI = 362.84, "
                                  "KD = 4.0305 (printed Kp = 81.001: a digit slip)",
                                  f"Kp = {g.Kp:.3f}, KI = {g.Ki:.2f}, KD = {g.Kd:.4f}",
                                  got == (81.010, 362.84, 4.0305)))
    if kind in ("pi", "pi-aw", "dob") and source == "ch3_3_standing":
        gains = load_preset("ch3_3", "dob")
        claims.append(dob_polynomial_claim(design.plant.den[1], design.plant.num[-1], gains["Kp"], gains["Ki"]))
    if kind == "imc" and source == "ch3_4":
        factor = rise_time_factor(3)
        thesis_lambda = design_controller("imc", load_plant("ch3_4", "imc"), Targets(rise_time=0.5 * factor))
        saturating = design_controller("imc", load_plant("ch3_4", "imc"), Targets(), (6.0,))
        claims.append(DesignClaim("3.4: rise time of F = 1/(lambda s + 1)^3 is 4.22 lambda",
                                  f"{factor:.4f} lambda; --rise-time {0.5 * factor:.4f} gives lambda = "
                                  f"{thesis_lambda.params['lambda']:.4g} s", round(factor, 2) == 4.22))
        lam = saturating.params["lambda"]
        claims.append(DesignClaim("3.4.3: lambda = 0.5 s so that u does not saturate (6 mm steps)",
                                  f"the smallest lambda without saturation at 6 mm is {lam:.3g} s", lam <= 0.5))
    return claims
