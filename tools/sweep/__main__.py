"""The command line: `python -m tools.sweep SPEC.toml --out table.csv [--jobs N | --dask ADDRESS]`.

Exit codes: 0 every run completed or was stopped by an FMU (the table says which), 1 some run failed (its row
says why; the table is written all the same), 2 nothing was written (a bad spec or option, a metric no run has,
an unreachable scheduler).
"""

import argparse
import os
import sys
from pathlib import Path

from . import SchedulerError, SpecError, load_spec, sweep, write_table

REPO_ROOT = Path(__file__).resolve().parents[2]


def default_fmu_tools() -> Path:
    """`$FMU_TOOLS`, else the release build's binary (where `cargo run --release -p fmu-tools` puts it)."""
    if "FMU_TOOLS" in os.environ:
        return Path(os.environ["FMU_TOOLS"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO_ROOT / "target"))
    return target / "release" / "fmu-tools"


def default_fmu_dir() -> Path:
    """`$FMU_DIR`, else the packaged FMUs' folder, as fmu-tools itself defaults."""
    return Path(os.environ.get("FMU_DIR", REPO_ROOT / "target" / "fmu"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tools.sweep",
        description="Run a sweep (scenarios x vehicles x parameter sets x controllers, one `fmu-tools run` each) "
                    "here or on a Dask cluster, and write one table. Format and examples: docs/sweeps.md.")
    parser.add_argument("spec", type=Path, help="the sweep specification (TOML)")
    parser.add_argument("--out", type=Path, required=True,
                        help="the table: markdown when it ends in .md, else CSV (every figure to the last digit)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=1, help="runs at a time on this machine (default 1)")
    where.add_argument("--dask", metavar="ADDRESS",
                       help="run on the Dask scheduler at ADDRESS (tcp://HOST:8786) instead; the paths below must "
                            "then hold on every worker")
    parser.add_argument("--fmu-tools", type=Path, default=None,
                        help="the fmu-tools binary (default: $FMU_TOOLS, else <repo>/target/release/fmu-tools)")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="the FMU folder the scenarios' FMU paths are relative to (default: $FMU_DIR, else "
                             "<repo>/target/fmu)")
    parser.add_argument("--root", type=Path, default=REPO_ROOT,
                        help="the folder each run starts in: scenarios' cycle paths are relative to it (default: "
                             "this repository)")
    parser.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                        help="a run still going after this long is stopped and reported failed (default: none)")
    options = parser.parse_args(argv)

    fmu_tools = options.fmu_tools or default_fmu_tools()
    fmu_dir = options.fmu_dir or default_fmu_dir()
    # On Dask the paths are the workers' and cannot be checked here.
    missing = missing_local_path(fmu_tools, fmu_dir, options.root) if options.dask is None else None
    if missing:
        print(f"sweep: {missing}", file=sys.stderr)
        return 2
    try:
        spec = load_spec(options.spec)
        tasks, header, rows = sweep(spec, fmu_tools, fmu_dir, options.root, jobs=options.jobs,
                                    dask_address=options.dask, timeout_s=options.timeout)
        write_table(options.out, header, rows)
    except (SpecError, SchedulerError) as error:
        print(f"sweep: {error}", file=sys.stderr)
        return 2

    status = header.index("status")
    counts = {kind: sum(row[status] == kind for row in rows) for kind in ("completed", "stopped", "failed")}
    print(f"sweep: {len(rows)} runs, {counts['completed']} completed, {counts['stopped']} stopped by an FMU, "
          f"{counts['failed']} failed: {options.out}")
    for task, row in zip(tasks, rows, strict=True):
        if row[status] == "failed":
            print(f"sweep: failed: {task.vehicle} / {task.scenario} / {task.parameter_set} / {task.controller}: "
                  f"{row[-1]}", file=sys.stderr)
    return 1 if counts["failed"] else 0


def missing_local_path(fmu_tools: Path, fmu_dir: Path, root: Path) -> str | None:
    """What is missing of what the runs need on this machine, or None."""
    if not (fmu_tools.is_file() and os.access(fmu_tools, os.X_OK)):
        return (f"no fmu-tools binary at {fmu_tools}: build it (`cargo build --release -p fmu-tools`) or "
                "give --fmu-tools or $FMU_TOOLS")
    if not fmu_dir.is_dir():
        return (f"no FMU folder at {fmu_dir}: package the FMUs (`fmu-tools package`) or give --fmu-dir or "
                "$FMU_DIR")
    if not root.is_dir():
        return f"--root {root}: no such folder"
    return None


if __name__ == "__main__":
    sys.exit(main())
