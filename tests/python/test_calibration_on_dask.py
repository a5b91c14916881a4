"""`fmu-tools calibrate --dask ADDRESS` (issue 13, item 4): the tuning's runs on a Dask `LocalCluster` of two
worker processes give the very calibration a local tuning gives (the same tuned values, model, report); a
scheduler that cannot be reached, workers without fmu-tools and a bridge that ends in the middle of the tuning
stop the calibration with the reason and write nothing."""

import json
import subprocess
import zipfile
from pathlib import Path

import distributed
import pytest

from conftest import REPO_ROOT, fmu_path
from test_reference_fmus import fmu_tools

# A short tuning and one short held-out span: the path is the point here, not the figures.
QUICK = ["--tune-seconds", "20", "--tune-iterations", "2", "--holdout", "tools/cycles/udds.csv",
         "--holdout-seconds", "30", "--quiet"]


def calibrate(out: Path, *options: str) -> subprocess.CompletedProcess:
    command = [str(fmu_tools()), "calibrate", str(fmu_path("test-vehicles/DeliveryVan")),
               "--interface", "tools/vehicles/deliveryvan.toml", "--driver", str(fmu_path("Driver")),
               *QUICK, "--out", str(out), *options]
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO_ROOT, timeout=600)


def calibration_json(folder: Path) -> dict:
    with zipfile.ZipFile(folder / "Driver.fmu") as archive:
        return json.loads(archive.read("resources/calibration.json"))


def tuned_table(stdout: str) -> list[str]:
    """The printed tuning table: each controller's objective and tuned values."""
    return [line for line in stdout.splitlines() if line.startswith(("| pid |", "| pi_ff_human |", "| mpc |"))]


@pytest.fixture(scope="module")
def cluster():
    # On the loopback only; no dashboard, and the scheduler's HTTP server (always started) on a free port.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as local_cluster:
        yield local_cluster


@pytest.fixture(scope="module")
def calibrations(tmp_path_factory, cluster) -> tuple[Path, Path, str]:
    """The van calibrated with the tuning here and on the cluster: (here, on Dask, Dask's output)."""
    folder = tmp_path_factory.mktemp("dask-calibration")
    here = calibrate(folder / "here")
    assert here.returncode == 0, here.stdout + here.stderr
    on_dask = calibrate(folder / "dask", "--dask", cluster.scheduler_address)
    assert on_dask.returncode == 0, on_dask.stdout + on_dask.stderr
    return folder / "here", folder / "dask", here.stdout, on_dask.stdout


def test_the_tuning_on_dask_gives_the_local_calibration(calibrations):
    here, on_dask, here_out, dask_out = calibrations
    table = tuned_table(here_out)
    print("\n".join(table))
    assert len(table) == 3
    assert tuned_table(dask_out) == table
    assert calibration_json(on_dask) == calibration_json(here)
    for name in ("model.json", "pi_ff.json", "report.md"):
        assert (on_dask / name).read_bytes() == (here / name).read_bytes(), name


def test_the_output_says_where_the_tuning_ran(calibrations, cluster):
    here, on_dask, _, _ = calibrations
    assert f"on the Dask cluster at {cluster.scheduler_address}" in (on_dask / "identification.md").read_text()
    assert "on this machine's cores" in (here / "identification.md").read_text()


def test_an_unreachable_scheduler_stops_the_calibration_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    result = calibrate(out, "--dask", "tcp://127.0.0.1:1")
    assert result.returncode == 1, result.stdout + result.stderr
    assert "the Dask cluster at tcp://127.0.0.1:1" in result.stderr and "cannot reach" in result.stderr, \
        result.stderr
    assert 'nothing was written (see docs/calibration.md, "Tuning on a Dask cluster")' in result.stderr
    assert not out.exists()


def test_workers_without_fmu_tools_stop_the_calibration_with_the_reason(tmp_path, cluster):
    out = tmp_path / "out"
    result = calibrate(out, "--dask", cluster.scheduler_address, "--dask-fmu-tools", "/nonexistent/fmu-tools")
    assert result.returncode == 1, result.stdout + result.stderr
    assert "no fmu-tools at /nonexistent/fmu-tools" in result.stderr, result.stderr
    assert not out.exists()


def test_a_bridge_that_ends_mid_tuning_stops_the_calibration_with_the_reason(tmp_path):
    # A stand-in for the bridge's Python: it takes the files, says it is ready, and ends at the first request.
    fake_python = tmp_path / "python"
    fake_python.write_text('#!/bin/sh\nread files\necho \'{"ready": true}\'\nread request\n'
                           'echo "lost the scheduler" >&2\nexit 1\n')
    fake_python.chmod(0o755)
    out = tmp_path / "out"
    result = calibrate(out, "--dask", "tcp://192.0.2.1:8786", "--dask-python", str(fake_python))
    assert result.returncode == 1, result.stdout + result.stderr
    assert ("error: the Dask cluster at tcp://192.0.2.1:8786: the bridge ended; the bridge said: lost the scheduler"
            in result.stderr), result.stderr
    assert not out.exists()
