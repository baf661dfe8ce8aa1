"""Figures of a design: Bode of L with the margins, |S| and |T|, step responses on the FMUs."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from tcpa_fmi.orchestration.controller_design.margins import frequency_responses
from tcpa_fmi.orchestration.controller_design.methods import ControllerDesign
from tcpa_fmi.orchestration.controller_design.outputs import write_atomic
from tcpa_fmi.orchestration.controller_design.verification import Verification


def _save(fig, path: Path) -> Path:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, metadata={"Software": None})
    return write_atomic(path, buffer.getvalue())


def design_figures(design: ControllerDesign, verification: Verification,
                   responses: list[tuple[float, np.ndarray]], out_dir: Path) -> list[Path]:
    """Write ``bode.png``, ``sensitivity.png`` and ``steps.png`` into ``out_dir``; return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fr = frequency_responses(design)
    m = verification.margins
    w = fr["omega"]
    paths = []
    fig, (ax_mag, ax_ph) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax_mag.semilogx(w, 20 * np.log10(np.abs(fr["L"])))
    ax_mag.axhline(0.0, color="grey", lw=0.8)
    ax_ph.semilogx(w, np.degrees(np.unwrap(np.angle(fr["L"]))))
    ax_ph.axhline(-180.0, color="grey", lw=0.8)
    if np.isfinite(m.crossover_rad_s):
        for ax in (ax_mag, ax_ph):
            ax.axvline(m.crossover_rad_s, color="C3", ls=":", lw=1)
    ax_mag.set_ylabel("|L| [dB]")
    ax_ph.set_ylabel("arg L [deg]")
    ax_ph.set_xlabel("omega [rad/s]")
    ax_mag.set_title(f"{design.kind}: GM {m.gain_margin_db:.1f} dB, PM {m.phase_margin_deg:.1f} deg "
                     f"at {m.crossover_rad_s:.3g} rad/s")
    paths.append(_save(fig, out_dir / "bode.png"))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogx(w, 20 * np.log10(np.abs(fr["S"])), label="|S|")
    ax.semilogx(w, 20 * np.log10(np.abs(fr["T"])), label="|T|")
    ax.set_xlabel("omega [rad/s]")
    ax.set_ylabel("[dB]")
    ax.set_title(f"Ms = {m.ms:.3f}, max |KS| = {m.max_ks:.3g}")
    ax.legend()
    paths.append(_save(fig, out_dir / "sensitivity.png"))
    plt.close(fig)

    fig, (ax_y, ax_u) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    output = "mechanics.y" if design.kind == "pid2dof" else "plant.y"
    for amplitude, result in responses:
        ax_y.plot(result["time"], result[output], label=f"A = {amplitude:g} %")
        ax_u.plot(result["time"], result["controller.u"])
    ax_y.set_ylabel("y [%]")
    ax_u.set_ylabel("u")
    ax_u.set_xlabel("t [s]")
    ax_y.legend(fontsize="small")
    ax_y.set_title("step responses (FMU co-simulation)")
    paths.append(_save(fig, out_dir / "steps.png"))
    plt.close(fig)
    return paths
