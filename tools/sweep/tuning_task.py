"""One run of a calibration's tuning on a Dask worker: `fmu-tools tuning-run` of one task, its outcome read back.

Standard library only, taking and returning plain data: the bridge (`tuning_bridge.py`) ships this module to the
workers by value, so a worker needs Python with dask and distributed and the fmu-tools binary, none of this
repository's code.
"""

import json
import os
import socket
import subprocess
import tempfile
import threading
from pathlib import Path

# The task's fields that name files: the bridge gives their keys, the worker its own copies' paths.
FILE_FIELDS = ("driver", "vehicle", "cycle")
# How much of fmu-tools' error stream a failure keeps.
MESSAGE_TAIL_LINES = 5


def run_tuning_task(fmu_tools: str, task: dict, files: dict) -> dict:
    """Runs `task` (a `RunTask` of driver-calibration's `remote` module, its file fields holding keys of
    `files`) and never raises. `files` maps each key to `[digest, file name, bytes]`.

    Returns `{"outcome": ...}` (fmu-tools' answer: the run's row, or why the candidate failed), or `{"error":
    ...}` naming the host when the task could not be run at all (no fmu-tools, a file that cannot be written).
    """
    try:
        local = {key: str(_materialised(*files[key])) for key in {task[field] for field in FILE_FIELDS}}
        task = dict(task, **{field: local[task[field]] for field in FILE_FIELDS})
        with tempfile.TemporaryDirectory(prefix="fmu-tuning-") as folder:
            task_file = Path(folder) / "task.json"
            task_file.write_text(json.dumps(task), encoding="utf-8")
            finished = subprocess.run([fmu_tools, "tuning-run", str(task_file)], capture_output=True, text=True,
                                      check=False)
        if finished.returncode != 0:
            return _error(f"fmu-tools tuning-run exited with {finished.returncode}: {_tail(finished.stderr)}")
        return {"outcome": json.loads(finished.stdout)}
    except FileNotFoundError as error:
        return _error(f"no fmu-tools at {fmu_tools} ({error})")
    except Exception as error:  # noqa: BLE001 - a task reports, it does not take the worker down
        return _error(f"{type(error).__name__}: {error}")


def _materialised(digest: str, name: str, content: bytes) -> Path:
    """The worker's copy of a file, kept by its digest in the temporary folder so that each worker writes each
    file once per calibration; written to a scratch name first, so a concurrent task never reads half a file."""
    path = Path(tempfile.gettempdir()) / "fmu-tools-tuning" / digest / name
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        scratch = path.with_name(f".{name}.{os.getpid()}.{threading.get_ident()}")
        scratch.write_bytes(content)
        os.replace(scratch, path)
    return path


def _error(message: str) -> dict:
    return {"error": f"{message} (on {socket.gethostname()})"}


def _tail(text: str) -> str:
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return " / ".join(lines[-MESSAGE_TAIL_LINES:]) or "(no output)"
