"""Write ``bench.csv``: a pulse record of an actuator that is not a thesis preset (docs/design.md).

The "actuator" is G(s) = 0.35/(s + 0.6) from u = v^2 [V^2] to y [%], driven by multilevel voltage
pulses and measured with white noise of 0.01 % (seed 3), sampled at 1 ms: columns time [s], v [V], y [%].
Usage: ``python docs/own_actuator_record.py bench.csv``.
"""

from __future__ import annotations

import sys

import numpy as np

from tcpa_fmi.models.lti import zoh_discretize

LEVELS = (4.0, 0.0, 2.0, 0.0, 3.0, 1.0, 0.0)
"""Voltage of each 10 s segment [V]."""


def record(path: str, sigma: float = 0.01, seed: int = 3) -> None:
    plant = zoh_discretize((0.35,), (1.0, 0.6), 0.001)
    v = np.repeat(LEVELS, 10000)
    x = plant.zero_state()
    y = np.empty_like(v)
    for k, vk in enumerate(v):
        y[k] = plant.output(x)
        x = plant.step(x, vk * vk)
    y += np.random.default_rng(seed).normal(0.0, sigma, y.size)
    t = np.arange(v.size) * 0.001
    np.savetxt(path, np.column_stack([t, v, y]), delimiter=",", header="time,v,y", comments="", fmt="%.6g")


if __name__ == "__main__":
    record(sys.argv[1] if len(sys.argv) > 1 else "bench.csv")
