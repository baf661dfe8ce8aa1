"""One pool for every scenario and FRA run writes what the scenarios run one by one write."""

from __future__ import annotations

import re

from tcpa_fmi.orchestration.api import run_and_identify as run_with_identification
from tcpa_fmi.orchestration.fra import run_fra_scenario
from tcpa_fmi.orchestration.scenario import load_scenario
from tcpa_fmi.orchestration.scenario_pool import run_pooled
from tests.conftest import REPO
from tests.orchestration.test_cli import SMALL


def _scenarios(tmp_path):
    text = (REPO / "orchestration" / "scenarios" / "ch2_fra.toml").read_text()
    text = text.replace('fmu = "TcpaLabPlant"\npreset = "lab_ch3_3"', 'fmu = "TcpaPlant"\npreset = "ch3_3_standing"')
    text = text.replace("f_min = 0.01", "f_min = 0.2").replace("n = 21", "n = 3")
    text = re.sub(r"conditions = \[.*\]", "conditions = [[1.0, 2.0], [0.5, 1.5]]", text)
    (tmp_path / "fra_small.toml").write_text(text)
    (tmp_path / "small.toml").write_text(SMALL)
    return [load_scenario(tmp_path / "small.toml"), load_scenario(tmp_path / "fra_small.toml")]


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix != ".png"}


def test_pooled_runs_write_the_files_of_runs_one_by_one(native_fmu_dir, tmp_path):
    small, fra = _scenarios(tmp_path)
    progress = []
    runs = run_pooled([small, fra], native_fmu_dir, tmp_path / "pooled", "native", 2, run_with_identification,
                      on_progress=progress.append)
    one_by_one = [run_with_identification(small, native_fmu_dir, tmp_path / "alone"),
                  run_fra_scenario(fra, native_fmu_dir, tmp_path / "alone", workers=1)]
    assert [r.scenario.id for r in runs] == [small.id, fra.id]
    assert sum(progress) == len(small.cases()) + 6
    assert _files(tmp_path / "pooled") == _files(tmp_path / "alone")
    for pooled, alone in zip(runs, one_by_one):
        assert pooled.entries == alone.entries
        assert [(c.measured, c.agrees) for c in pooled.claims] == [(c.measured, c.agrees) for c in alone.claims]
        assert [p.name for p in pooled.figures] == [p.name for p in alone.figures]
    assert runs[1].timings["simulate"] > 0 and "figures" in runs[1].timings
