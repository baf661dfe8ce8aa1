"""Monte Carlo sweeps (``tcpa-fmi sweep``): distributions, reproducibility, Dask execution, failures, resume."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from tcpa_fmi.orchestration.scenario import Case, load_scenario
from tcpa_fmi.orchestration.sweeps import SweepOptionError, SweepSpec, on_dask, parse_vary, parse_varies, run_serial, run_sweep
from tcpa_fmi.orchestration.sweeps.runner import SampleRunner
from tcpa_fmi.orchestration.sweeps.run import batch_size, nominal_values, plan_batches, selected_cases
from tcpa_fmi.orchestration.sweeps.store import SweepStore
from tcpa_fmi.orchestration.sweeps.summary import summarize
from tcpa_fmi.orchestration.sweeps.sampling import draw_sample


# ch3_2_step cut to 3 s and the 6 % step of PI and PI-AW: two cases of 3000 steps
STEP = textwrap.dedent("""
    id = "sweep_step"
    title = "PI vs PI-AW, 6 % step, for the sweep tests"
    stop_time = 3.0
    step_size = 0.001
    connections = [
        ["reference.r", "controller.r"],
        ["plant.y", "controller.y"],
        ["controller.v", "plant.v"],
    ]

    [components.reference]
    fmu = "Reference"
    preset = "ch3_2"
    parameters = { kind = "step", start_time = 0.2, offset = 0.0, amplitude = 6.0 }

    [components.controller]
    fmu = "PiController"
    preset = "ch3_2"

    [components.plant]
    fmu = "TcpaPlant"
    preset = "ch3_2"

    [axes.controller]
    PI = { "controller.anti_windup" = false }
    PI-AW = { "controller.anti_windup" = true }

    [metrics]
    output = "plant.y"
    reference = "reference.r"
    window = [0.0, 3.0]

    [[claims]]
    thesis = "PI-AW overshoots less than PI"
    metric = "overshoot_pct"
    where = { controller = "PI-AW" }
    versus = { controller = "PI" }
    check = "ratio_below"
    bound = 1.0
""")

VARY = ("plant.b0=pct:20", "controller.Kp=uniform:-30,100")
"""Kp < 0 (about a quarter of the samples) is rejected by the PiController FMU: a failed sample."""


@pytest.fixture(scope="module")
def fmu_root(fmu_build) -> Path:
    """``--fmu-dir`` holding the pythonfmu flavor of the FMUs (those of the scenario among them) in ``python/``."""
    return fmu_build


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep_scenario") / "sweep_step.toml"
    path.write_text(STEP, encoding="utf-8")
    return path


def spec_of(scenario_file: Path, samples: int = 6, seed: int = 11) -> SweepSpec:
    return SweepSpec(load_scenario(scenario_file), parse_varies(list(VARY)), samples, seed)


@pytest.fixture(scope="module")
def serial(fmu_root, scenario_file, tmp_path_factory):
    """The reference: the sweep run batch after batch in this process."""
    return run_sweep(spec_of(scenario_file), fmu_root / "python", tmp_path_factory.mktemp("serial"),
                     executor=run_serial)


def same_rows(a: list[dict], b: list[dict]) -> bool:
    """Equal rows, NaN equal to NaN (json round trip turns both into null)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


# -- sampling -----------------------------------------------------------------------------------


@pytest.mark.parametrize("text, reason", [
    ("plant.b0", "COMPONENT.PARAM=DIST"),
    ("b0=pct:20", "COMPONENT.PARAM=DIST"),
    ("plant.b0=beta:1,2", "DIST must be"),
    ("plant.b0=pct:x", "takes numbers"),
    ("plant.b0=pct:-5", "P must be > 0"),
    ("plant.b0=pct:5,6", "takes P"),
    ("plant.b0=uniform:2,1", "LO < HI"),
    ("plant.b0=uniform:1", "takes two numbers"),
    ("plant.b0=normal:1,0", "SD > 0"),
    ("plant.b0=normal:nan,1", "finite"),
], ids=["no-dist", "no-component", "unknown-dist", "not-a-number", "negative-pct", "pct-two-args",
        "uniform-reversed", "uniform-one-arg", "normal-zero-sd", "nan"])
def test_malformed_vary_names_the_option_and_value(text, reason):
    with pytest.raises(SweepOptionError) as info:
        parse_vary(text)
    assert str(info.value).startswith(f"--vary {text}: ") and reason in str(info.value)


def test_a_parameter_varied_twice_is_refused():
    with pytest.raises(SweepOptionError, match=r"--vary plant.b0=pct:5: plant.b0 is already varied"):
        parse_varies(["plant.b0=pct:10", "plant.b0=pct:5"])


@pytest.mark.parametrize("text, check", [
    ("plant.b0=pct:20", lambda x: abs(x.mean() - 1) < 0.01 and 0.8 <= x.min() < 0.81 and 1.19 < x.max() <= 1.2),
    ("plant.b0=uniform:2,5", lambda x: abs(x.mean() - 3.5) < 0.05 and 2 <= x.min() < 2.02 and 4.98 < x.max() <= 5),
    ("plant.b0=normal:80,8", lambda x: abs(x.mean() - 80) < 0.4 and abs(x.std() - 8) < 0.3),
], ids=["pct-factor-within-20-percent", "uniform", "normal"])
def test_distributions(text, check):
    varies = parse_varies([text])
    x = np.array([draw_sample(varies, 5, i).draws[0] for i in range(4000)])
    assert check(x)
    assert varies[0].value(1.1, 90.0) == pytest.approx(99.0 if varies[0].kind == "pct" else 1.1)


def test_a_sample_depends_on_seed_and_index_only():
    varies = parse_varies(list(VARY))
    forward = [draw_sample(varies, 3, i) for i in range(50)]
    assert [draw_sample(varies, 3, i) for i in reversed(range(50))][::-1] == forward
    assert len({s.draws for s in forward}) == 50
    assert draw_sample(varies, 4, 0).draws != forward[0].draws
    # the seed column reproduces a sample on its own
    rng = np.random.default_rng(forward[7].seed)
    assert forward[7].draws == (1 + rng.uniform(-0.2, 0.2), rng.uniform(-30, 100))


def test_batching_does_not_change_the_samples(scenario_file):
    spec = spec_of(scenario_file, samples=7)
    nominal = {c.name: {"plant.b0": 94.44, "controller.Kp": 80.0} for c in spec.scenario.cases()}
    runs = lambda size: [r for b in plan_batches(spec, spec.scenario.cases(), nominal, size) for r in b.runs]  # noqa: E731
    assert runs(1) == runs(3) == runs(7)


def test_a_batch_is_a_few_arrays_whatever_its_samples(scenario_file):
    """dask keeps its last messages to each worker (distributed.admin.low-level-log-length): a batch holding a
    Python object per sample kept every batch of a sweep in the client's memory."""
    import pickle

    spec = spec_of(scenario_file, samples=2000)
    cases = spec.scenario.cases()
    nominal = {c.name: {"plant.b0": 94.44, "controller.Kp": 80.0} for c in cases}
    batch = plan_batches(spec, cases, nominal, 2000)[0]
    values_per_sample = 1 + 1 + len(VARY) + len(cases) * len(VARY)  # index, seed, draws, each case's values
    assert len(pickle.dumps(batch)) < 8 * values_per_sample * 2000 + 4096
    assert all(array.dtype != object for array in (batch.samples, batch.seeds, batch.draws, batch.values))
    sample = draw_sample(spec.varies, spec.seed, 1234)
    run = batch.runs[1234]
    assert run.sample == sample and run.values == {
        c.name: {"plant.b0": sample.draws[0] * 94.44, "controller.Kp": sample.draws[1]} for c in cases}


@pytest.mark.parametrize("samples, sample_seconds, size", [
    (200, 0.12, 4),      # about half a second of runs per batch
    (200, 5.0, 1),       # a sample longer than a batch: one per batch
    (1000, 0.004, 63),   # still at least 16 batches
    (1000, 0.00013, 385),  # short runs: but at least 50 ms of runs a batch (3 batches)
    (6, 0.02, 3),        # a few samples: 50 ms a batch too
    (6, 1.0, 1),
    (10, 0.0, 1),        # no time measured: 16 batches or one sample each
], ids=["by-time", "long-samples", "at-least-16-batches", "at-least-50-ms", "few-samples", "few-long-samples",
        "untimed"])
def test_batches_are_sized_from_the_measured_sample_time(samples, sample_seconds, size):
    assert batch_size(samples, sample_seconds) == size


def test_a_sample_is_timed_in_cpu_time_not_in_wall_time(fmu_root, scenario_file, monkeypatch):
    spec = spec_of(scenario_file)
    run = SampleRunner.run

    def waiting(self, case, values):  # a loaded machine: wall time passes, the thread does not run
        time.sleep(1.0)
        return run(self, case, values)

    monkeypatch.setattr(SampleRunner, "run", waiting)
    cases = selected_cases(spec.scenario, ())
    _, seconds = nominal_values(spec, cases, fmu_root / "python")
    assert 0 < seconds < 1.0 * len(cases)


def test_resume_keeps_the_batch_size_the_sweep_started_with(tmp_path):
    store = SweepStore(tmp_path / "s")
    assert store.previous_batch_size() is None
    store.start({"batch_size": 2, "samples": 9}, resume=False)
    assert store.previous_batch_size() == 2


# -- runs ---------------------------------------------------------------------------------------


def test_options_that_do_not_fit_the_scenario_are_named(fmu_root, scenario_file, tmp_path):
    scenario = load_scenario(scenario_file)
    bad = [
        (SweepSpec(scenario, parse_varies(["plant.bogus=pct:10"]), 2), r"--vary plant.bogus=pct:10: 'bogus' is not "
         r"a Real parameter of FMU TcpaPlant \(its Real parameters: a0, a1, a2, b0"),
        (SweepSpec(scenario, parse_varies(["motor.b0=pct:10"]), 2), r"--vary motor.b0=pct:10: unknown component"),
        (SweepSpec(scenario, parse_varies(["plant.b0=pct:10"]), 2, cases=("PID",)), r"--case PID: not a case"),
        (SweepSpec(scenario, parse_varies(["plant.b0=pct:10"]), 0), r"--samples 0: must be at least 1"),
    ]
    for spec, message in bad:
        with pytest.raises(SweepOptionError, match=message):
            run_sweep(spec, fmu_root / "python", tmp_path, executor=run_serial)


def test_failed_sample_is_recorded_with_the_fmu_message(serial, scenario_file):
    rows = serial.rows
    assert len(rows) == 6 * 2 and [r["sample"] for r in rows] == [i // 2 for i in range(12)]
    failed = [r for r in rows if r["error"]]
    assert failed and len(failed) < len(rows)
    for r in rows:
        if r["values"]["controller.Kp"] < 0:
            assert "controller (exitInitializationMode) failed" in r["error"]
            assert f"Kp = {r['values']['controller.Kp']!r} must be >= 0" in r["error"]
            assert r["metrics"] == {}
        else:
            assert r["error"] == "" and r["metrics"]["rmse"] > 0
    # pct applies to the value each case would use: b0 = 94.44 (preset ch3_2) times the sample's factor
    assert all(0.8 * 94.44 <= r["values"]["plant.b0"] <= 1.2 * 94.44 for r in rows)
    summary = json.loads((serial.out_dir / "summary.json").read_text())
    assert summary["failed_samples"] == len({r["sample"] for r in failed})
    claim = summary["claims"][0]
    assert claim["evaluated"] == 6 - summary["failed_samples"] and claim["fraction"] == claim["holds"] / claim["evaluated"]
    stats = summary["metrics"]["controller-PI-AW"]["overshoot_pct"]
    assert stats["n"] == claim["evaluated"] and stats["min"] <= stats["p5"] <= stats["p50"] <= stats["p95"] <= stats["max"]
    # the statistics read column by column from samples.parquet are those of the rows in memory
    spec = spec_of(scenario_file)
    config = json.loads((serial.out_dir / "sweep.json").read_text())
    in_memory = summarize(spec.scenario, list(serial.layout.cases), spec.varies, config, rows)
    assert summary["metrics"] == json.loads(json.dumps(in_memory["metrics"]))
    csv_lines = (serial.out_dir / "samples.csv").read_text().splitlines()
    assert csv_lines[0] == ("sample,seed,case,controller,plant.b0,controller.Kp,overshoot_pct,rmse,rise_time_s,"
                            "settling_time_s,max_error,error")
    assert len(csv_lines) == 1 + 12
    assert {p.name for p in serial.figures} >= {"distribution_overshoot_pct.png", "plant.b0_vs_metrics.png",
                                                "controller.Kp_vs_metrics.png"}
    assert "## Thesis claims" in (serial.out_dir / "summary.md").read_text()


def test_a_samples_plan_is_the_one_the_master_makes_for_its_values(fmu_root, scenario_file, tmp_path):
    """The runner makes a case's plan once and replaces the varied start values in it; with an event that
    scales a varied parameter (relative to its start value) it makes every sample's plan in full."""
    scaled = tmp_path / "sweep_step_event.toml"
    scaled.write_text(STEP.replace('id = "sweep_step"', 'id = "sweep_step_event"')
                      + '\n[[events]]\ntime = 1.0\nset = { "plant.b0" = { scale = 0.8 } }\n', encoding="utf-8")
    for path in (scenario_file, scaled):
        scenario = load_scenario(path)
        runner = SampleRunner(scenario, fmu_root / "python")
        try:
            for values in ({"plant.b0": 90.0, "controller.Kp": 70.0}, {"plant.b0": 101.5, "controller.Kp": 85.0}):
                for case in scenario.cases():
                    plan = runner.plan(case, values)
                    full = runner.master.plan(Case(case.name, case.labels, {**case.settings, **values}))
                    assert plan.components == full.components and plan.events == full.events
                    assert [o.name for o in plan.outputs] == ["plant.y", "reference.r"]  # the metrics' signals
            assert [e.setting.value for e in plan.events] == ([0.8 * 101.5] if path == scaled else [])
        finally:
            runner.close()


def test_local_cluster_of_two_processes_equals_the_serial_run(serial, fmu_root, scenario_file, tmp_path):
    result = run_sweep(spec_of(scenario_file), fmu_root / "python", tmp_path, executor=on_dask(workers=2))
    assert same_rows(result.rows, serial.rows)
    assert (result.out_dir / "samples.csv").read_bytes() == (serial.out_dir / "samples.csv").read_bytes()


def test_pause_profiler_stops_the_workers_profiler_until_it_is_unregistered():
    from distributed import Client, LocalCluster

    from tcpa_fmi.orchestration.sweeps.execution import PauseProfiler

    def running(dask_worker):
        return [dask_worker.periodic_callbacks[name].is_running() for name in PauseProfiler.CALLBACKS]

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        assert list(client.run(running).values()) == [[True, True]]
        client.register_plugin(PauseProfiler(), name="pause-profiler")
        assert list(client.run(running).values()) == [[False, False]]
        client.unregister_worker_plugin("pause-profiler")
        assert list(client.run(running).values()) == [[True, True]]


def test_interrupted_sweep_keeps_its_batches_and_resume_finishes_it(serial, fmu_root, scenario_file, tmp_path):
    seen = []

    def interrupt_after_two_batches(done, total):
        seen.append(done)
        if len(seen) == 3:  # the start and two completed batches
            raise KeyboardInterrupt

    spec = spec_of(scenario_file)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, fmu_root / "python", tmp_path, executor=run_serial, progress=interrupt_after_two_batches)
    folder = tmp_path / "sweep_step-sweep"
    kept = sorted(folder.glob("parts/batch-*.parquet"))
    assert [p.name for p in kept] == ["batch-00000.parquet", "batch-00001.parquet"] and not (folder / "samples.csv").exists()
    stamps = [p.stat().st_mtime_ns for p in kept]

    with pytest.raises(SweepOptionError, match=r"--resume .*holds a different sweep: seed was 11, now 12"):
        run_sweep(spec_of(scenario_file, seed=12), fmu_root / "python", tmp_path, executor=run_serial, resume=True)
    progress = []
    result = run_sweep(spec, fmu_root / "python", tmp_path, executor=run_serial, resume=True,
                       progress=lambda done, total: progress.append(done))
    assert result.ran_batches == 4 and progress[0] == 2 and progress[-1] == 6
    assert [p.stat().st_mtime_ns for p in kept] == stamps
    assert same_rows(result.rows, serial.rows)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(process: subprocess.Popen) -> None:
    process.terminate()
    try:
        process.wait(timeout=15)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def test_cli_sweep_against_a_dask_scheduler_with_two_workers(serial, fmu_root, scenario_file, tmp_path):
    from distributed import Client

    dask = Path(sys.executable).with_name("dask")
    address = f"tcp://127.0.0.1:{free_port()}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                                   "--no-dashboard"], cwd=tmp_path, **quiet)]
    try:
        for i in range(2):
            processes.append(subprocess.Popen(
                [str(dask), "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                 "--local-directory", str(tmp_path / f"worker{i}")], cwd=tmp_path, **quiet))
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        script = Path(sys.executable).with_name("tcpa-fmi")
        args = [str(scenario_file), *(a for v in VARY for a in ("--vary", v)), "--samples", "6", "--seed", "11",
                "--scheduler", address, "--out", str(tmp_path / "results"), "--flavor", "python",
                "--fmu-dir", str(fmu_root)]
        done = subprocess.run([str(script), "sweep", *args], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    finally:
        for process in reversed(processes):
            stop(process)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"on the cluster at {address}" in " ".join(done.stdout.split())
    folder = tmp_path / "results" / "sweep_step-sweep"
    assert (folder / "samples.csv").read_bytes() == (serial.out_dir / "samples.csv").read_bytes()
