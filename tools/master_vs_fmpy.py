"""Speed of `fmu-tools simulate` against fmpy's `simulate_fmu` on the Reference FMUs (FMI 2.0 builds in
<repo>/../shared/fixtures/reference-fmus-2.0/), the same step and output interval, and whether the results are the
same (largest difference over every variable). Prints a Markdown table for docs/master.md.

    .venv/bin/python tools/master_vs_fmpy.py [--repeat 5]

Each figure is the best of --repeat runs: ours is the whole command (process start, unzip, load, run, CSV out)
and the run inside it (instantiate to terminate, as the command reports it), fmpy's the `simulate_fmu` call in
this process (unzip, load, run, result array). Then the closed loop of our two FMUs (the ARB transient, 16 L,
PID): `fmu-tools bench --scenario`, this master against the fmpy loop of tests/python/cosim_loop.py.
"""

import argparse
import csv
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
REFERENCE_DIR = REPO_ROOT.parent / "shared" / "fixtures" / "reference-fmus-2.0"
CASES = [("BouncingBall", 0.01, 3.0), ("Dahlquist", 0.1, 10.0), ("Feedthrough", 0.004, 2.0),
         ("Resource", 0.002, 1.0), ("Stair", 0.2, 10.0), ("VanDerPol", 0.01, 20.0)]


def best_of(repeat, run):
    best = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        elapsed = time.perf_counter() - start
        best = elapsed if best is None or elapsed < best else best
    return best, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--fmu-tools", default=str(REPO_ROOT / "target" / "release" / "fmu-tools"))
    args = parser.parse_args()
    if not REFERENCE_DIR.is_dir():
        sys.exit(f"{REFERENCE_DIR} is absent: the Reference FMUs come with the shared folder beside the repository")
    print("| FMU | steps | fmu-tools simulate, command [ms] | its run [ms] | fmpy simulate_fmu [ms] | "
          "fmpy / command | largest difference |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.csv"
        for name, step, stop in CASES:
            fmu = str(REFERENCE_DIR / f"{name}.fmu")
            command = [args.fmu_tools, "simulate", fmu, "--stop-time", str(stop), "--step-size", str(step),
                       "--output-interval", str(step), "--output-file", str(out)]
            ours_s, _ = best_of(args.repeat, lambda: subprocess.run(command, check=True, capture_output=True))
            runs_ms = []
            for _ in range(args.repeat):
                stderr = subprocess.run(command, check=True, capture_output=True, text=True).stderr
                runs_ms.append(float(re.search(r"([0-9.]+) ms wall time", stderr).group(1)))
            theirs_s, reference = best_of(args.repeat, lambda: fmpy.simulate_fmu(
                fmu, fmi_type="CoSimulation", stop_time=stop, step_size=step, output_interval=step))
            with open(out, newline="") as file:
                rows = list(csv.DictReader(file))
            largest = 0.0
            for column in reference.dtype.names[1:]:
                ours = np.array([float(r[column]) if r[column] not in ("true", "false") else r[column] == "true"
                                 for r in rows], dtype=float)
                largest = max(largest, float(np.max(np.abs(ours - reference[column].astype(float)))))
            print(f"| {name} | {int(round(stop / step))} | {ours_s * 1e3:.1f} | {min(runs_ms):.2f} | "
                  f"{theirs_s * 1e3:.1f} | {theirs_s / ours_s:.1f} | {largest:g} |")
    print()
    print("Closed loop (`fmu-tools bench --scenario tools/scenarios/arb_transient_dc16.toml --repeat 1`):")
    print()
    bench = subprocess.run([args.fmu_tools, "bench", "--scenario", "tools/scenarios/arb_transient_dc16.toml",
                            "--repeat", "1"], cwd=REPO_ROOT, check=True, capture_output=True, text=True)
    for line in bench.stdout.splitlines():
        print(f"    {line}")


if __name__ == "__main__":
    main()
