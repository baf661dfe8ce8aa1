"""Write ``examples/quickstart.ipynb`` (outputs empty) from the cells below: ``python examples/make_quickstart.py``.

The notebook is data generated from this script so that its cells are reviewed as code;
``tests/test_notebook.py`` executes it and fails on any error.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

CELLS = [
    ("md", """# tcpa-fmi quickstart

Co-simulate the thesis scenarios from Python. `tcpa_fmi.run` returns, per case, the NumPy
structured array `fmpy.simulate_fmu` returns (`time` [s] and one `component.variable` field per
signal). FMUs are built on first use into `fmus/build` (a source checkout), the per-user cache (an
installed wheel) or `$TCPA_FMI_FMU_DIR`; nothing is written unless `out=` is given."""),
    ("code", """import matplotlib.pyplot as plt
import numpy as np
from fmpy import simulate_fmu

import tcpa_fmi"""),
    ("md", """## Run a scenario: PI against PI with anti-windup (thesis Figs. 15-17)

`ch3_2_step` steps the reference of the TCPA plant under a PI controller with and without
anti-windup; here the 6 % step of each."""),
    ("code", """cases = ["controller-PI_amplitude-6", "controller-PI-AW_amplitude-6"]
result = tcpa_fmi.run("ch3_2_step", cases=cases)
for case in cases:
    print(f"{case}: overshoot {result.metrics[case]['overshoot_pct']:.2f} %, "
          f"settling time {result.metrics[case]['settling_time_s']:.3f} s")"""),
    ("code", """fig, ax = plt.subplots(figsize=(7, 3.5))
for case, label in zip(cases, ["PI", "PI-AW"]):
    r = result.results[case]
    ax.plot(r["time"], r["plant.y"], label=label)
ax.plot(r["time"], r["reference.r"], "k--", linewidth=0.8, label="reference")
ax.set_xlabel("time [s]")
ax.set_ylabel("displacement y [%]")
ax.set_xlim(0.5, 4)
ax.legend()"""),
    ("md", """## Change a gain

`set=` overrides a parameter of every case, as `tcpa-fmi run --set controller.Kp=30` does
(Kp in V/%)."""),
    ("code", """aw = cases[1]
lower = tcpa_fmi.run("ch3_2_step", cases=[aw], set={"controller.Kp": 30.0})
print(f"Kp nominal: overshoot {result.metrics[aw]['overshoot_pct']:.2f} %; "
      f"Kp = 30 V/%: overshoot {lower.metrics[aw]['overshoot_pct']:.2f} %")
assert not np.array_equal(lower.results[aw]["plant.y"], result.results[aw]["plant.y"])"""),
    ("md", """## A 50-sample Monte Carlo sweep

Kp and Ki drawn within +/- 20 % of their design values; `workers=1` runs the samples in this
process (`workers=None` starts a dask LocalCluster on every core). The sweep writes
`results/ch3_2_step-sweep/` (samples.csv, summary, figures)."""),
    ("code", """sweep = tcpa_fmi.sweep("ch3_2_step", ["controller.Kp=pct:20", "controller.Ki=pct:20"], 50,
                            cases=[aw], workers=1, out="results")
overshoot = [row["metrics"]["overshoot_pct"] for row in sweep.rows]
print(f"{sweep.summary['runs']} runs, {sweep.summary['failed_runs']} failed; "
      f"overshoot {np.min(overshoot):.2f} .. {np.max(overshoot):.2f} %")
plt.hist(overshoot, bins=15)
plt.xlabel("overshoot [%]")"""),
    ("md", """## One FMU with plain FMPy

`tcpa_fmi.fmu_path` gives the built FMU (building it on first use); any FMI importer runs it.
Here the TCPA plant alone, 1 V held on its input `v`."""),
    ("code", """plant = tcpa_fmi.fmu_path("TcpaPlant")
alone = simulate_fmu(str(plant), stop_time=10.0, output_interval=0.01, start_values={"v": 1.0}, output=["y", "u"])
print(f"y(10 s) = {alone['y'][-1]:.4f} %, u = {alone['u'][-1]:.3f} V^2")
plt.plot(alone["time"], alone["y"])
plt.xlabel("time [s]")
plt.ylabel("y [%]")"""),
]


def notebook() -> nbformat.NotebookNode:
    """The quickstart notebook, every output empty."""
    nb = new_notebook(cells=[new_markdown_cell(text) if kind == "md" else new_code_cell(text) for kind, text in CELLS])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


if __name__ == "__main__":
    path = Path(__file__).with_name("quickstart.ipynb")
    nbformat.write(notebook(), path)
    print(f"wrote {path}")
