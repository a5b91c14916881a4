"""The sweep's table: one row per task, in the spec's order, as CSV (every figure to the last digit) or markdown
(three decimals, for reading); written whole or not at all."""

import csv
import io
import os
from pathlib import Path

from .spec import SpecError, Task

KEY_COLUMNS = ("vehicle", "scenario", "parameter_set", "controller")


def table_rows(tasks: list[Task], results: list[dict], metrics: tuple[str, ...]) -> tuple[list[str], list[list]]:
    """The header and one row per task: its names, its status, the chosen figures (empty where the run wrote no
    metrics or has no such figure, or the figure is null), its message. A figure name that no run has is
    refused, with the names there are."""
    check_metric_names(metrics, [result["metrics"] for result in results if result.get("metrics") is not None])
    header = [*KEY_COLUMNS, "status", *metrics, "message"]
    rows = []
    for task, result in zip(tasks, results, strict=True):
        values = [figure(result.get("metrics"), name) for name in metrics]
        message = " ".join(str(result.get("message", "")).split())  # one line, whatever the error said
        rows.append([task.vehicle, task.scenario, task.parameter_set, task.controller, result["status"], *values,
                     message])
    return header, rows


def check_metric_names(metrics: tuple[str, ...], documents: list[dict]) -> None:
    """Refuses a name that is a figure in none of `documents` (when there is any), naming the ones there are."""
    if not documents:
        return
    known = {name for document in documents for name in figure_names(document)}
    for name in metrics:
        if name in known:
            continue
        under = sorted(figure for figure in known if figure.startswith(name + "."))
        if under:
            raise SpecError(f"metric {name!r} is a group of figures, not one: {', '.join(under)}")
        raise SpecError(f"metric {name!r} is in no run's metrics.json; the figures there: "
                        f"{', '.join(sorted(known))}")


def figure(metrics: dict | None, name: str) -> object:
    """The figure at the dotted path `name` (`j2951.iwr_pct`) of metrics.json's "metrics", or None."""
    node: object = metrics
    for part in name.split("."):
        if not isinstance(node, dict):
            return None
        node = node.get(part)
    return None if isinstance(node, dict | list) else node


def figure_names(node: object, prefix: str = "") -> list[str]:
    """Every dotted path to a number, boolean or null under `node` (lists, such as the step list, left out)."""
    if not isinstance(node, dict):
        return []
    names = []
    for key, value in node.items():
        if isinstance(value, dict):
            names += figure_names(value, f"{prefix}{key}.")
        elif not isinstance(value, list):
            names.append(f"{prefix}{key}")
    return names


def write_table(path: Path, header: list[str], rows: list[list]) -> None:
    """Writes the table as markdown when `path` ends in `.md`, else as CSV, through a temporary file in the
    same folder renamed over `path`, so that a reader never sees half a table."""
    path = Path(path)
    text = _markdown(header, rows) if path.suffix == ".md" else _csv(header, rows)
    path.parent.mkdir(parents=True, exist_ok=True)
    # Beside `path` (a rename within one file system is atomic), named by process, created anew ("x"), with the
    # permissions any new file gets.
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "x", encoding="utf-8", newline="") as file:
            file.write(text)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def cell(value: object) -> str:
    """A value as CSV holds it: floats as their shortest exact text, so equal figures give equal cells."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _csv(header: list[str], rows: list[list]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([cell(value) for value in row] for row in rows)
    return buffer.getvalue()


def _markdown(header: list[str], rows: list[list]) -> str:
    def shown(value: object) -> str:
        text = f"{value:.3f}" if isinstance(value, float) else cell(value)
        return text.replace("|", "\\|").replace("\n", " ")

    numeric = [all(isinstance(row[k], int | float) and not isinstance(row[k], bool) or row[k] is None
                   for row in rows) for k in range(len(header))]
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join("---:" if right else "---" for right in numeric) + "|"]
    lines += ["| " + " | ".join(shown(value) for value in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"
