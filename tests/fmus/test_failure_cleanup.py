"""A failed FMU call must leave the process healthy after the instance is freed.

pythonfmu releases its Python references twice when a slave call raises
(once on the error, once in fmi2FreeInstance); without the extra references
of ModelSlave._fail that corrupted the heap ("corrupted double-linked list",
segfaults in the garbage collector).  The check runs in a subprocess, where a
crash shows as a non-zero exit instead of killing the test session.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent('''
    import gc, sys
    from fmpy import simulate_fmu
    from fmpy.fmi1 import FMICallException
    fmu_dir = sys.argv[1]
    failures = 0
    for i in range(25):
        for name, start in (("TcpaPlant", {"order": 4}), ("PiController", {"u_max": -1.0}),
                            ("Reference", {"kind": "bogus"})):
            try:
                simulate_fmu(f"{fmu_dir}/{name}.fmu", start_values=start, stop_time=0.01)
            except FMICallException:
                failures += 1
            gc.collect()
    print(failures)
''')


def test_repeated_failures_and_frees_do_not_corrupt_the_process(fmu_dir, tmp_path):
    script = tmp_path / "fail_often.py"
    script.write_text(SCRIPT, encoding="utf-8")
    done = subprocess.run([sys.executable, str(script), str(fmu_dir)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split()[-1] == "75"
