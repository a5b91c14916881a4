"""The bridge between `fmu-tools calibrate --dask ADDRESS` and a Dask scheduler (docs/calibration.md).

`python -m tools.sweep.tuning_bridge ADDRESS WORKER_FMU_TOOLS`, started by fmu-tools for each tuning search, reads
JSON lines on its input and answers each with one line:

- first `{"files": [[key, path], ...]}`: the files the runs need (the driver copy, the vehicle FMU, the cycles),
  read here and sent to every worker once; answered `{"ready": true}`, or `{"error": ...}` when the scheduler
  cannot be reached or a file cannot be read;
- then `{"tasks": [task, ...]}`, one task per calibration cycle, each run as one `fmu-tools tuning-run` on a worker
  (`tuning_task.py`); answered `{"results": [result, ...]}` in the tasks' order.

It ends when its input ends. Nothing else is written to its output; Dask's own log goes to the error stream.
"""

import hashlib
import json
import operator
import sys
from pathlib import Path

from . import tuning_task

# How long the first connection to the scheduler may take.
CONNECT_TIMEOUT = "20s"


def reply(message: dict) -> None:
    sys.stdout.write(json.dumps(message) + "\n")
    sys.stdout.flush()


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m tools.sweep.tuning_bridge ADDRESS WORKER_FMU_TOOLS", file=sys.stderr)
        return 2
    address, worker_fmu_tools = argv
    first = sys.stdin.readline()
    if not first:
        return 0
    try:
        files = {key: Path(path) for key, path in json.loads(first)["files"]}
        contents = {key: path.read_bytes() for key, path in files.items()}
    except (OSError, ValueError, KeyError, TypeError) as error:
        reply({"error": f"the bridge cannot read the files: {error}"})
        return 1

    import cloudpickle
    from distributed import Client

    try:
        client = Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as error:
        reply({"error": f"cannot reach the scheduler: {error}"})
        return 1
    with client:
        # The files go to every worker once; each task then names them by key. Not under a key hashed from the
        # content: the bridges of one calibration (one per search, several at a time) scatter the same files,
        # and keys shared between clients collide as one client releases them (dask/distributed#3703); the
        # workers were seen retrying each other's copies for minutes.
        scattered = {key: [hashlib.sha256(content).hexdigest()[:24], files[key].name,
                           client.scatter(content, broadcast=True, hash=False)]
                     for key, content in contents.items()}
        # As the sweep's executor does: the task function travels by value, so the workers need none of this
        # repository's Python code.
        cloudpickle.register_pickle_by_value(tuning_task)
        try:
            code = cloudpickle.dumps(tuning_task.run_tuning_task)
        finally:
            cloudpickle.unregister_pickle_by_value(tuning_task)
        function = client.submit(cloudpickle.loads, code, pure=False)
        reply({"ready": True})
        for line in sys.stdin:
            tasks = json.loads(line)["tasks"]
            futures = [client.submit(operator.call, function, worker_fmu_tools, task,
                                     {task[field]: scattered[task[field]] for field in tuning_task.FILE_FIELDS},
                                     pure=False)
                       for task in tasks]
            results = []
            for future in futures:
                try:
                    results.append(future.result())
                except Exception as error:  # noqa: BLE001 - a lost worker fails its task, and says so
                    results.append({"error": f"the Dask task did not finish: {type(error).__name__}: {error}"})
            reply({"results": results})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
