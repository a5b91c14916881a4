"""One sweep task, on whichever machine runs it: one `fmu-tools run` in a fresh folder, its metrics.json read back.

This module uses the standard library only and takes and returns plain dicts: the Dask executor ships it to the
workers by value (cloudpickle), so a worker needs Python with dask and distributed, the fmu-tools binary and the
FMU folder, but none of this repository's Python code.
"""

import json
import socket
import subprocess
import tempfile
from pathlib import Path

# How much of fmu-tools' output a failed run's message keeps: enough for its error line, not its whole table.
MESSAGE_TAIL_LINES = 5


def run_task(request: dict) -> dict:
    """Runs one request and never raises: whatever goes wrong becomes a `failed` result that names the host, so
    that a sweep's table shows every task, however it ended.

    `request` holds `scenario_file` (the file name to write the scenario under: its stem is the scenario's default
    name), `scenario_text` (the scenario TOML as the client read it, so that the workers need no copy of the
    scenarios), `controller`, `settings` (`FMU.NAME=VALUE` strings for `--set`), `fmu_tools`, `fmu_dir`, `root`
    (the folder the run starts in: cycle paths in scenarios are relative to it) and `timeout_s` (or None).

    The result holds `status` (`completed`, `stopped` when an FMU ended the run before its stop time, or
    `failed`), `message` (fmu-tools' outcome or error for a run that did not complete, with the host for a failed
    one, else empty) and `metrics` (metrics.json's "metrics", or None when the run wrote none).
    """
    try:
        with tempfile.TemporaryDirectory(prefix="fmu-sweep-") as folder:
            result = _run_in(Path(folder), request)
    except Exception as error:  # noqa: BLE001 - a task reports, it does not take the sweep down
        result = _failed(f"{type(error).__name__}: {error}")
    if result["status"] == "failed":
        result["message"] += f" (on {socket.gethostname()})"
    return result


def _run_in(folder: Path, request: dict) -> dict:
    scenario = folder / request["scenario_file"]
    scenario.write_text(request["scenario_text"], encoding="utf-8")
    out = folder / "out"
    command = [request["fmu_tools"], "run", str(scenario), "--controller", request["controller"], "--out", str(out),
               "--fmu-dir", request["fmu_dir"]]
    for setting in request["settings"]:
        command += ["--set", setting]
    if not Path(request["root"]).is_dir():
        return _failed(f"no folder {request['root']} to run in (--root)")
    try:
        finished = subprocess.run(command, cwd=request["root"], capture_output=True, text=True,
                                  timeout=request["timeout_s"], check=False)
    except FileNotFoundError:
        return _failed(f"no fmu-tools at {request['fmu_tools']}")
    except subprocess.TimeoutExpired:
        return _failed(f"fmu-tools run did not finish within {request['timeout_s']} s")

    # The run writes <out>/<scenario name>/<controller>/metrics.json; the name may be the file's own `name`, so
    # the one metrics.json there is taken rather than a path rebuilt from the names.
    written = sorted(out.glob("*/*/metrics.json"))
    if finished.returncode != 0 and not written:
        return _failed(f"fmu-tools run exited with {finished.returncode}: {_tail(finished)}")
    if len(written) != 1:
        return _failed(f"fmu-tools run wrote {len(written)} metrics.json files, expected one: {_tail(finished)}")
    document = json.loads(written[0].read_text(encoding="utf-8"))
    if finished.returncode != 0 or document.get("failed"):
        status = "failed"
    elif document.get("completed"):
        status = "completed"
    else:
        status = "stopped"
    message = "" if status == "completed" else str(document.get("outcome") or _tail(finished))
    return {"status": status, "message": message, "metrics": document.get("metrics")}


def _failed(message: str) -> dict:
    return {"status": "failed", "message": message, "metrics": None}


def _tail(finished: subprocess.CompletedProcess) -> str:
    """The last lines of fmu-tools' error stream (where it says what went wrong), else of its output."""
    for stream in (finished.stderr, finished.stdout):
        lines = [line.strip() for line in stream.splitlines() if line.strip()]
        if lines:
            return " / ".join(lines[-MESSAGE_TAIL_LINES:])
    return "(no output)"
