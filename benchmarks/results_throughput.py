"""Result CSV values written per second and seconds to draw a scenario's figures, beside another checkout's.

The data are a scenario's committed reference results
(``orchestration/reference_results/<scenario>``, read with FMPy, stored
decimated) interpolated linearly onto the scenario's communication grid
(t0 + k step_size up to stop_time: as many rows as a run writes), so both
trees write and draw the same arrays:

- **CSV**: :func:`tcpa_fmi.orchestration.results.write_case_csv` of every case into a
  temporary folder, best of ``--repeat``; values/s = rows x columns / wall;
- **figures**: :func:`tcpa_fmi.orchestration.plots.plot_scenario` of the scenario, best
  of ``--repeat`` after one warm-up (fonts, caches).

With ``--baseline DIR`` (a checkout of an earlier commit) the same
measurement runs in a subprocess whose imports resolve to ``DIR``, before and
after this tree's (the best of each), and the script prints both, their
ratios, and whether the CSV files of the two are byte-identical.

Run:  python benchmarks/results_throughput.py [--scenario ch3_2_step] [--repeat 3] [--baseline DIR]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def on_grid(result, scenario):
    """``result`` interpolated linearly onto the scenario's communication points (a structured array)."""
    import numpy as np

    t0 = getattr(scenario, "start_time", 0.0)  # older trees' scenarios start at 0
    n = int(round((scenario.stop_time - t0) / scenario.step_size))
    time_ = t0 + np.arange(n + 1) * scenario.step_size
    out = np.empty(n + 1, dtype=result.dtype)
    out["time"] = time_
    for name in result.dtype.names[1:]:
        out[name] = np.interp(time_, result["time"], result[name])
    return out


def measure(scenario_id: str, repeat: int) -> dict:
    """CSV and figure timings of the tree the imports resolve to (this checkout, or PYTHONPATH's)."""
    from fmpy.util import read_csv

    from checkouts import orchestration

    plot_scenario = orchestration("plots").plot_scenario
    write_case_csv = orchestration("results").write_case_csv
    load_scenario = orchestration("scenario").load_scenario

    scenario = load_scenario(scenario_id)
    cases = scenario.cases()
    folder = REPO / "orchestration" / "reference_results" / scenario_id
    results = {case.name: on_grid(read_csv(folder / f"{case.name}.csv"), scenario) for case in cases}
    values = sum(len(r) * len(r.dtype.names) for r in results.values())
    csv_walls, figure_walls = [], []
    digest = hashlib.sha256()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for i in range(repeat):
            start = time.perf_counter()
            for name, result in results.items():
                write_case_csv(out / f"{name}.csv", result)
            csv_walls.append(time.perf_counter() - start)
        for name in results:
            digest.update((out / f"{name}.csv").read_bytes())
        plot_scenario(scenario, results, cases, out / "warm-up")
        for i in range(repeat):
            start = time.perf_counter()
            pngs = plot_scenario(scenario, results, cases, out / f"figures{i}")
            figure_walls.append(time.perf_counter() - start)
    return {"values": values, "csv": min(csv_walls), "figures": min(figure_walls), "pngs": len(pngs),
            "csv_sha256": digest.hexdigest(), "tree": str(Path(orchestration().__file__).resolve().parents[1])}


def baseline_run(checkout: Path, scenario_id: str, repeat: int) -> dict:
    """:func:`measure` on another checkout (a subprocess whose imports resolve there)."""
    from checkouts import environment

    python, env = environment(checkout)
    command = [python, str(Path(__file__).resolve()), "--worker", "--scenario", scenario_id,
               "--repeat", str(repeat)]
    out = subprocess.run(command, env=env, cwd=checkout, capture_output=True, text=True, check=True).stdout
    row = json.loads(out.strip().splitlines()[-1])
    if Path(row["tree"]).resolve() != checkout.resolve():
        raise RuntimeError(f"the baseline run imported {row['tree']}, not {checkout}")
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="ch3_2_step", help="scenario whose reference results are used")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions; the best is reported")
    parser.add_argument("--baseline", type=Path, help="another checkout measured too, in the same run")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(measure(args.scenario, args.repeat)))
        return
    runs = [baseline_run(args.baseline, args.scenario, args.repeat)] if args.baseline else []
    new = measure(args.scenario, args.repeat)
    if args.baseline:
        runs.append(baseline_run(args.baseline, args.scenario, args.repeat))
    print(f"{args.scenario}: {new['values']:,} values of CSV, {new['pngs']} PNGs, best of {args.repeat}")
    print(f"{'tree':<12}{'CSV [s]':>9}{'CSV values/s':>15}{'figures [s]':>13}")
    rows = []
    if runs:
        baseline = {"csv": min(r["csv"] for r in runs), "figures": min(r["figures"] for r in runs),
                 "values": runs[0]["values"]}
        rows.append(("baseline", baseline))
    rows.append(("this tree", new))
    for label, row in rows:
        print(f"{label:<12}{row['csv']:>9.3f}{row['values'] / row['csv']:>15,.0f}{row['figures']:>13.2f}")
    if runs:
        same = all(r["csv_sha256"] == new["csv_sha256"] for r in runs)
        csv_walls = ", ".join(f"{r['csv']:.3f}" for r in runs)
        figure_walls = ", ".join(f"{r['figures']:.2f}" for r in runs)
        print(f"ratio: CSV {baseline['csv'] / new['csv']:.2f}x, figures {baseline['figures'] / new['figures']:.2f}x; "
              f"CSV files {'byte-identical' if same else 'DIFFERENT'} to the baseline's "
              f"(baseline = {args.baseline}, runs before and after: {csv_walls} s CSV, {figure_walls} s figures)")


if __name__ == "__main__":
    main()
