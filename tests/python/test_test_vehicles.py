"""The test vehicles for calibration (CityBus, ElectricTruck, DeliveryVan; issue 13) under fmpy: validation by
fmpy and by the FMU Manipulation Toolbox, their interfaces, and a short open-loop drive each (pull away, brake
to a stop) that only checks the vehicle moves, stops and stays physical. These vehicles are fixtures for
calibrating a driver to an unseen vehicle, so nothing here judges how well a driver tracks on them."""


import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import fmu_path
from fmu_checks import fmutool_check_output

# Per vehicle: the accelerator and brake inputs and their full scale, the speed output and its factor to m/s,
# the variables that must (and must not) be there with their causality.
VEHICLES = {
    "CityBus": {
        "accelerator": ("accelerator_pedal", 100.0), "brake": ("brake_pedal", 100.0),
        "speed": ("speed", 1.0),
        "present": {"road_grade": "input", "gear": "output", "engine_speed": "output",
                    "converter_locked": "output", "mass": "parameter", "shift_time": "parameter"},
        "absent": [],
    },
    "ElectricTruck": {
        "accelerator": ("accelerator_pedal", 100.0), "brake": ("brake_pedal", 100.0),
        "speed": ("speed", 1.0),
        "present": {"road_grade": "input", "motor_speed": "output", "motor_torque": "output",
                    "friction_brake_force": "output", "mass": "parameter", "coast_regen_torque": "parameter"},
        "absent": ["gear", "engine_speed"],
    },
    "DeliveryVan": {
        "accelerator": ("throttle", 1.0), "brake": ("brake", 1.0),
        "speed": ("vehicle_speed_kmh", 1.0 / 3.6),
        "present": {"slope_percent": "input", "current_gear": "output", "engine_rpm": "output",
                    "payload_kg": "parameter", "curb_mass_kg": "parameter"},
        "absent": ["accelerator_pedal", "brake_pedal", "speed", "gear", "engine_speed", "mass"],
    },
}


@pytest.fixture(scope="module", params=list(VEHICLES))
def vehicle(request):
    return request.param, fmu_path(f"test-vehicles/{request.param}")


def test_fmpy_validate_reports_no_problem(vehicle):
    _, fmu = vehicle
    problems = validate_fmu(str(fmu))
    assert problems == [], problems


def test_fmutool_check_passes(vehicle, tmp_path):
    _, fmu = vehicle
    output = fmutool_check_output(fmu, tmp_path)
    assert "seems to be compliant with FMI-2.0" in output, output
    assert "No semantic error" in output, output
    assert "ERROR" not in output, output


def test_model_description_has_the_vehicles_own_interface(vehicle):
    name, fmu = vehicle
    spec = VEHICLES[name]
    md = read_model_description(str(fmu))
    by_name = {v.name: v for v in md.modelVariables}
    expected = {spec["accelerator"][0]: "input", spec["brake"][0]: "input", spec["speed"][0]: "output",
                **spec["present"]}
    for variable, causality in expected.items():
        assert variable in by_name, f"{name} has no {variable}"
        assert by_name[variable].causality == causality, variable
    for variable in spec["absent"]:
        assert variable not in by_name, f"{name} should not have {variable}"
    assert not md.coSimulation.canGetAndSetFMUstate
    assert md.coSimulation.canHandleVariableCommunicationStepSize


def pull_away_and_stop(spec):
    """Half accelerator for 30 s, then coast 2 s, then half brake to the end (60 s), as steps."""
    accelerator, full_accelerator = spec["accelerator"]
    brake, full_brake = spec["brake"]
    schedule = [(0.0, 0.5, 0.0), (30.0, 0.0, 0.0), (32.0, 0.0, 0.5), (60.0, 0.0, 0.5)]
    rows = []
    for i, (t, gas, stop) in enumerate(schedule):
        if i > 0:
            rows.append((t, schedule[i - 1][1] * full_accelerator, schedule[i - 1][2] * full_brake))
        rows.append((t, gas * full_accelerator, stop * full_brake))
    return np.array(rows, dtype=[("time", np.float64), (accelerator, np.float64), (brake, np.float64)])


def test_pulls_away_and_brakes_to_a_stop(vehicle):
    name, fmu = vehicle
    spec = VEHICLES[name]
    speed, to_mps = spec["speed"]
    result = simulate_fmu(str(fmu), stop_time=60.0, output_interval=0.1, input=pull_away_and_stop(spec),
                          output=[speed])
    speed_mps = result[speed] * to_mps
    assert np.all(np.isfinite(speed_mps)) and np.all(speed_mps >= 0.0)
    at_30_s = speed_mps[np.searchsorted(result["time"], 30.0)]
    assert at_30_s > 5.0, f"{name} at 30 s: {at_30_s} m/s"
    assert speed_mps[-1] == 0.0, f"{name} does not stop: {speed_mps[-1]} m/s"


def test_the_speed_does_not_depend_on_the_communication_step(vehicle):
    # The physics runs at its own fixed internal step whatever the master's step (whole steps only): traces
    # at 10 ms and 25 ms agree at their common points.
    name, fmu = vehicle
    spec = VEHICLES[name]
    speed, _ = spec["speed"]
    traces = [simulate_fmu(str(fmu), stop_time=40.0, output_interval=step, input=pull_away_and_stop(spec),
                           output=[speed]) for step in (0.01, 0.025)]
    fine, coarse = traces
    fine_t, coarse_t = np.round(fine["time"], 6), np.round(coarse["time"], 6)
    in_both_fine, in_both_coarse = np.isin(fine_t, coarse_t), np.isin(coarse_t, fine_t)
    assert in_both_fine.sum() == in_both_coarse.sum() > 700
    assert np.allclose(fine[speed][in_both_fine], coarse[speed][in_both_coarse], atol=1e-9)
