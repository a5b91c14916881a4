"""Where the tasks run: a local thread pool or a Dask cluster, behind one function that returns the results in
the tasks' order, whatever order they finished in."""

import operator
from concurrent.futures import ThreadPoolExecutor

from . import run
from .run import run_task


class SchedulerError(RuntimeError):
    """The Dask scheduler could not be reached: nothing ran."""


def run_requests(requests: list[dict], jobs: int = 1, dask_address: str | None = None) -> list[dict]:
    """Runs each request (see `run.run_task`) with `jobs` at a time here, or on the Dask scheduler at
    `dask_address`; one result per request, in order. A task that fails gives a `failed` result, never an
    exception, so that the table has a row for it."""
    if dask_address is not None:
        return _on_dask(requests, dask_address)
    # Threads suffice: each task waits on its own fmu-tools process, which does the work.
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        return list(pool.map(run_task, requests))


def _on_dask(requests: list[dict], address: str) -> list[dict]:
    import cloudpickle
    from distributed import Client

    try:
        client = Client(address)
    except OSError as error:
        raise SchedulerError(f"cannot reach the Dask scheduler at {address}: {error}") from None
    with client:
        # run_task travels as data, pickled by value: a first task turns the bytes back into the function on a
        # worker, and each run calls it there. So the scheduler (which unpickles every task it is given) and the
        # workers need dask and distributed, not this package on their Python path.
        cloudpickle.register_pickle_by_value(run)
        try:
            code = cloudpickle.dumps(run_task)
        finally:
            cloudpickle.unregister_pickle_by_value(run)
        function = client.submit(cloudpickle.loads, code, pure=False)
        # pure=False: two equal requests are still two runs, and a rerun is never taken from a cache.
        futures = [client.submit(operator.call, function, request, pure=False) for request in requests]
        results = []
        for future in futures:
            try:
                results.append(future.result())
            except Exception as error:  # noqa: BLE001 - a lost worker fails its task, not the sweep
                results.append({"status": "failed", "metrics": None,
                                "message": f"the Dask task did not finish: {type(error).__name__}: {error}"})
        return results
