"""The calibrated Driver.fmu that `fmu-tools calibrate` writes, under third-party tools: fmpy and the FMU
Manipulation Toolbox accept it, fmpy reads the start values calibration.json gives and the binary holds them
after instantiation, the MPC drives on the identified model under fmpy, and fmpy cannot instantiate a copy whose
calibration.json was edited after the copy was made."""

import json
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import REPO_ROOT, fmu_path
from test_reference_fmus import fmu_tools
from fmu_checks import fmutool_check_output


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """The van calibrated with a short tuning and one short held-out span: (the copy, its calibration.json)."""
    out = tmp_path_factory.mktemp("calibration") / "van"
    command = [str(fmu_tools()), "calibrate", str(fmu_path("test-vehicles/DeliveryVan")),
               "--interface", "tools/vehicles/deliveryvan.toml", "--driver", str(fmu_path("Driver")),
               "--tune-seconds", "20", "--tune-iterations", "2",
               "--holdout", "tools/cycles/udds.csv", "--holdout-seconds", "30", "--out", str(out), "--quiet"]
    result = subprocess.run(command, capture_output=True, text=True, cwd=REPO_ROOT, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    copy = out / "Driver.fmu"
    with zipfile.ZipFile(copy) as archive:
        calibration = json.loads(archive.read("resources/calibration.json"))
    return copy, calibration


def test_fmpy_validate_reports_no_problem(calibrated):
    copy, _ = calibrated
    assert validate_fmu(str(copy)) == []


def test_fmutool_check_passes(calibrated, tmp_path):
    copy, _ = calibrated
    output = fmutool_check_output(copy, tmp_path)
    assert "No semantic error" in output and "ERROR" not in output, output


def test_fmpy_reads_the_calibration_as_start_values_and_the_binary_holds_them(calibrated, tmp_path):
    copy, calibration = calibrated
    md = read_model_description(str(copy))
    shipped = read_model_description(str(fmu_path("Driver")))
    assert md.guid != shipped.guid
    by_name = {v.name: v for v in md.modelVariables}
    starts = calibration["start_values"]
    assert starts["ff_mass"] == 3500.0  # the van's, from its map
    unzipped = extract(str(copy), unzipdir=str(tmp_path / "unzipped"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="Driver", instanceName="copy")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        for name, value in starts.items():
            variable = by_name[name]
            if isinstance(value, bool):
                assert variable.start == ("true" if value else "false"), name
                assert slave.getBoolean([variable.valueReference])[0] == value, name
            else:
                assert float(variable.start) == value, name
                assert slave.getReal([variable.valueReference])[0] == value, name
        slave.exitInitializationMode()
        slave.terminate()
    finally:
        slave.freeInstance()


def test_the_mpc_of_the_copy_presses_the_gas_for_a_rise_under_fmpy(calibrated):
    copy, _ = calibrated
    # A step in the desired speed at 1 s (the time stamp repeated: fmpy interpolates inputs).
    signals = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 5.0, 0.0), (10.0, 5.0, 0.0)],
                       dtype=[("time", np.float64), ("desired_speed", np.float64), ("speed", np.float64)])
    result = simulate_fmu(str(copy), stop_time=10.0, output_interval=0.1, input=signals,
                          start_values={"controller": 3}, output=["accelerator_pedal", "brake_pedal"])
    assert result["accelerator_pedal"].max() > 10.0
    assert np.all((result["accelerator_pedal"] == 0.0) | (result["brake_pedal"] == 0.0))


def test_a_copy_whose_calibration_was_edited_is_refused(calibrated, tmp_path):
    copy, _ = calibrated
    edited = tmp_path / "Edited.fmu"
    with zipfile.ZipFile(copy) as source, zipfile.ZipFile(edited, "w", zipfile.ZIP_DEFLATED) as target:
        for entry in source.infolist():
            data = source.read(entry.filename)
            if entry.filename == "resources/calibration.json":
                data = data.replace(b'"ff_mass": 3500.0', b'"ff_mass": 3600.0')
                assert b'"ff_mass": 3600.0' in data
            target.writestr(entry.filename, data)
    with pytest.raises(Exception, match="instantiate"):
        simulate_fmu(str(edited), stop_time=1.0)
