"""Sweeps of `fmu-tools run`: scenarios x vehicles x parameter sets x controllers, run here or on a Dask cluster,
gathered into one table (docs/sweeps.md).

    python -m tools.sweep SPEC.toml --out table.csv [--jobs N | --dask tcp://HOST:8786]

`spec` reads and expands the specification, `run` is one task (the part that runs on a worker), `executors` runs
the tasks locally or on Dask, `table` gathers and writes the results; `sweep` below ties them together.
"""

from pathlib import Path

from .executors import SchedulerError, run_requests
from .spec import Spec, SpecError, Task, expand, load_spec
from .table import table_rows, write_table

__all__ = ["SchedulerError", "Spec", "SpecError", "Task", "expand", "load_spec", "sweep", "write_table"]


def sweep(spec: Spec, fmu_tools: Path, fmu_dir: Path, root: Path, jobs: int = 1, dask_address: str | None = None,
          timeout_s: float | None = None) -> tuple[list[Task], list[str], list[list]]:
    """Runs every task of `spec` and returns them with the table (header, rows); the same whichever executor.

    The paths are passed to the runs as given, made absolute here: on Dask they must hold on every worker.
    """
    tasks = expand(spec)
    texts = {path: path.read_text(encoding="utf-8") for path in {task.scenario_path for task in tasks}}
    requests = [{
        "scenario_file": task.scenario_path.name,
        "scenario_text": texts[task.scenario_path],
        "controller": task.controller,
        "settings": list(task.settings),
        "fmu_tools": str(Path(fmu_tools).absolute()),
        "fmu_dir": str(Path(fmu_dir).absolute()),
        "root": str(Path(root).absolute()),
        "timeout_s": timeout_s,
    } for task in tasks]
    results = run_requests(requests, jobs=jobs, dask_address=dask_address)
    header, rows = table_rows(tasks, results, spec.metrics)
    return tasks, header, rows
