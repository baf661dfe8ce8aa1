"""Every FMU runs from its file alone and reproduces its committed Cross-Check reference case.

One fresh virtual environment holds only fmpy, numpy and scipy (no tcpa-fmi, no pythonfmu); one isolated
process there simulates every FMU's reference case with ``fmpy.simulate_fmu``, one FMU after the other.
"""

from __future__ import annotations

import json
import os
import subprocess
import textwrap

import pytest

from tcpa_fmi.fmu.build import flavor_dir, fmu_sources
from tests.conftest import REPO

NAMES = [s.name for s in fmu_sources(REPO / "fmus")]

SCRIPT = textwrap.dedent('''
    import importlib.util, json, os, sys
    import numpy as np
    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    assert importlib.util.find_spec("tcpa_fmi") is None and importlib.util.find_spec("pythonfmu") is None
    fmu_dir, ref_dir, out = sys.argv[1], sys.argv[2], sys.argv[3]
    deviations = {}
    for name in sys.argv[4:]:
        folder = os.path.join(ref_dir, name)
        ref = read_csv(os.path.join(folder, name + "_ref.csv"))
        inputs = os.path.join(folder, name + "_in.csv")
        inputs = read_csv(inputs) if os.path.exists(inputs) else None
        # FMPy's co-simulation steps by the output interval: step at 1 ms, keep every reference row
        every = round(float(ref["time"][1] - ref["time"][0]) / 0.001)
        res = simulate_fmu(os.path.join(fmu_dir, name + ".fmu"), start_time=0.0, stop_time=float(ref["time"][-1]),
                           step_size=0.001, output_interval=0.001, input=inputs,
                           output=list(ref.dtype.names[1:]))[::every]
        deviations[name] = {c: float(np.max(np.abs(res[c] - ref[c]))) for c in ref.dtype.names[1:]}
        deviations[name]["rows"] = [len(res), len(ref)]
    json.dump(deviations, open(out, "w"))
''')


@pytest.mark.parametrize("flavor", ["native", "python"])
def test_every_fmu_reproduces_its_reference_case_in_a_bare_environment(bare_python, fmu_build, flavor, tmp_path):
    fmu_dir = flavor_dir(fmu_build, flavor)
    (tmp_path / "run.py").write_text(SCRIPT, encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    done = subprocess.run([str(bare_python), "-I", "run.py", str(fmu_dir), str(REPO / "fmus"), "out.json", *NAMES],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    deviations = json.loads((tmp_path / "out.json").read_text())
    assert sorted(deviations) == sorted(NAMES)
    for name, columns in deviations.items():
        rows = columns.pop("rows")
        assert rows[0] == rows[1], name
        assert all(d <= 1e-9 for d in columns.values()), (name, columns)
