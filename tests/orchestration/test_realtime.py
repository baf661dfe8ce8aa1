"""``tcpa-fmi run --realtime``: the C loop paced to the wall clock on absolute deadlines, its lateness measured.

- a 2 s paced run (ch3_2_step PI-AW 6 %, 2001 points at 1 ms) takes 2 s of wall time within 2 %, and its rows
  equal the unpaced run's bit for bit (each point is the unpaced loop's own cosim_run);
- through the CLI, a 2 s scenario at --rtf 2 takes 1 s within 2 % and prints the lateness table;
- pacing over a deliberately slow component (its DoStep sleeps 5 ms at three points) reports the overruns: at
  least the three slow points' successors are later than one step, the largest lateness at least 4 ms;
- --rtf without --realtime, or a non-positive --rtf, is refused (exit 2).
"""

from __future__ import annotations

import ctypes
import time

import numpy as np

CASE = "controller-PI-AW_amplitude-6"

SCENARIO = """id = "paced_step"
title = "ch3_2_step's PI-AW 6 % step over 2 s"
stop_time = 2.0
step_size = 0.001
connections = [["reference.r", "controller.r"], ["plant.y", "controller.y"], ["controller.v", "plant.v"]]
record = ["controller.u"]

[components.reference]
fmu = "Reference"
preset = "ch3_2"
parameters = { kind = "step", start_time = 1.0, offset = 0.0, amplitude = 6.0 }

[components.controller]
fmu = "PiController"
preset = "ch3_2"
parameters = { anti_windup = true }

[components.plant]
fmu = "TcpaPlant"
preset = "ch3_2"
"""


def test_paced_run_takes_its_simulated_time_and_equals_the_unpaced_run(native_fmu_dir):
    import tcpa_fmi
    from tcpa_fmi.orchestration.native_loop.realtime import lateness_table, run_realtime

    begin = time.perf_counter()
    done = run_realtime("ch3_2_step", cases=[CASE], fmu_dir=native_fmu_dir, stop_time=2.0)
    outer = time.perf_counter() - begin
    case = done.cases[0]
    assert len(case.result) == 2001 and case.simulated == 2.0
    assert abs(case.wall - 2.0) <= 0.02 * 2.0, f"wall time {case.wall:.4f} s for 2 s simulated"
    assert outer >= 2.0
    assert case.lateness["points"] == 2001 and 0 <= case.lateness["p50"] <= case.lateness["p99"] <= case.lateness["max"]
    print(lateness_table(done))
    plain = tcpa_fmi.run("ch3_2_step", cases=[CASE], fmu_dir=native_fmu_dir).results[CASE]
    for name in case.result.dtype.names:
        assert np.array_equal(case.result[name].view(np.uint64), plain[name][:2001].view(np.uint64)), name


def test_run_realtime_through_the_cli_prints_the_lateness_table(native_fmu_dir, tmp_path, capsys):
    from tcpa_fmi.orchestration.cli import main

    scenario = tmp_path / "paced_step.toml"
    scenario.write_text(SCENARIO)
    begin = time.perf_counter()
    code = main(["run", str(scenario), "--realtime", "--rtf", "2", "--fmu-dir", str(native_fmu_dir),
                 "--out", str(tmp_path / "out")])
    wall = time.perf_counter() - begin
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "paced_step at rtf 2" in printed and "| p50 | p99 | max | overruns (> 1 step) |" in printed
    row = next(line for line in printed.splitlines() if "| 2001 |" in line)
    assert abs(float(row.split("|")[3]) - 1.0) <= 0.02, row
    assert wall >= 1.0
    assert (tmp_path / "out" / "paced_step" / "metrics.json").is_file()  # the whole horizon: run's files


def test_pacing_over_a_slow_component_reports_the_overruns(native_fmu_dir):
    from tcpa_fmi.orchestration.master import Master
    from tcpa_fmi.orchestration.native_loop.realtime import PacedSegments, paced_master_class, run_realtime

    slow_points = {500, 1000, 1500}
    keep = []

    class SlowPlant(paced_master_class()):
        def _segments(self, plan):
            bound, _ = Master._segments(self, plan)
            c = bound.components[[e.name for e in plan.components].index("plant")]
            original, h = c.do_step, plan.step_size

            def do_step(instance, t, step, no_set):
                if int(round(t / h)) in slow_points:
                    time.sleep(0.005)
                return original(instance, t, step, no_set)

            c.do_step = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                         ctypes.c_int)(do_step)
            keep.append(c.do_step)
            return bound, PacedSegments(self.pacer.library, bound, self.pacer)

    done = run_realtime("ch3_2_step", cases=[CASE], fmu_dir=native_fmu_dir, stop_time=2.0, master_class=SlowPlant)
    late = done.cases[0].lateness
    assert late["overruns"] >= len(slow_points), late
    assert late["max"] >= 0.004, late


def test_realtime_options_are_checked(tmp_path, capsys):
    from tcpa_fmi.orchestration.cli import main

    assert main(["run", "ch3_2_step", "--rtf", "2", "--out", str(tmp_path / "o")]) == 2
    assert "give --realtime too" in capsys.readouterr().err
    assert main(["run", "ch3_2_step", "--realtime", "--rtf", "0", "--out", str(tmp_path / "o")]) == 2
    assert "--rtf 0.0" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
