"""examples/quickstart.ipynb executes without error (nbclient, a kernel of this venv, in an empty folder).

The notebook's FMUs come from the suite's shared build (``$TCPA_FMI_FMU_DIR`` pointed at it), so
nothing is built here; the notebook's ``results/`` land in the temporary working folder.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK = REPO / "examples" / "quickstart.ipynb"


def test_quickstart_notebook_is_the_one_its_script_writes():
    sys.path.insert(0, str(NOTEBOOK.parent))
    try:
        from make_quickstart import notebook
    finally:
        sys.path.remove(str(NOTEBOOK.parent))
    committed = nbformat.read(NOTEBOOK, as_version=4)
    assert [c.source for c in committed.cells] == [c.source for c in notebook().cells]
    assert all(not c.get("outputs") for c in committed.cells if c.cell_type == "code")


def test_quickstart_notebook_runs_without_error(fmu_build, tmp_path, monkeypatch):
    monkeypatch.setenv("TCPA_FMI_FMU_DIR", str(fmu_build))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    built = sorted(fmu_build.rglob("*.fmu"))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, naming the cell, on any error
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "overshoot" in printed and "50 runs, 0 failed" in printed
    assert (tmp_path / "results" / "ch3_2_step-sweep" / "samples.csv").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
    assert sorted(fmu_build.rglob("*.fmu")) == built  # the suite's FMUs were used, none built
