"""The vehicle FMU under fmpy: validation, independence of the communication step, several instances."""


import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from fmu_checks import fmutool_check_output

STOP_TIME_S = 600.0


def pedal_profile() -> np.ndarray:
    """A 600 s pedal schedule with steps on whole seconds: pull away, accelerate, cruise, brake, coast,
    accelerate again, brake to a stop. Each change repeats its time stamp so fmpy applies it as a step
    (fmpy interpolates inputs linearly otherwise) and inserts a communication point there."""
    # (time [s], accelerator [%], brake [%])
    schedule = [
        (0, 30, 0), (20, 60, 0), (60, 100, 0), (120, 45, 0), (200, 0, 0), (210, 0, 30),
        (230, 0, 0), (240, 80, 0), (330, 25, 0), (420, 0, 0), (430, 0, 60), (470, 0, 0),
        (480, 70, 0), (540, 0, 0), (545, 0, 100), (600, 0, 100),
    ]
    rows = []
    for i, (t, gas, brake) in enumerate(schedule):
        if i > 0:
            _, previous_gas, previous_brake = schedule[i - 1]
            rows.append((t, previous_gas, previous_brake))
        rows.append((t, gas, brake))
    return np.array(rows, dtype=[("time", np.float64), ("accelerator_pedal", np.float64),
                                 ("brake_pedal", np.float64)])


def simulate(fmu, step_s, start_values=None):
    return simulate_fmu(
        str(fmu), stop_time=STOP_TIME_S, output_interval=step_s, input=pedal_profile(),
        start_values=start_values or {},
        output=["speed", "gear", "engine_speed", "distance"],
    )


def test_fmpy_validate_reports_no_problem(vehicle_fmu):
    problems = validate_fmu(str(vehicle_fmu))
    assert problems == [], problems


def test_fmutool_check_passes(vehicle_fmu, tmp_path):
    output = fmutool_check_output(vehicle_fmu, tmp_path)
    assert "seems to be compliant with FMI-2.0" in output, output
    assert "No semantic error" in output, output
    assert "ERROR" not in output, output


def test_model_description_has_the_public_interface(vehicle_fmu):
    md = read_model_description(str(vehicle_fmu))
    by_name = {v.name: v for v in md.modelVariables}
    for name in ["accelerator_pedal", "brake_pedal", "road_grade"]:
        assert by_name[name].causality == "input"
    for name in ["speed", "acceleration", "distance", "gear", "engine_speed", "shift_in_progress",
                 "engine_torque"]:
        assert by_name[name].causality == "output"
    for name in ["engine", "mass"]:
        assert by_name[name].causality == "parameter"
    assert md.coSimulation.canHandleVariableCommunicationStepSize


@pytest.fixture(scope="module")
def traces(vehicle_fmu):
    return {step: simulate(vehicle_fmu, step) for step in (0.01, 0.0125, 0.1)}


def test_speed_trace_is_the_same_at_every_communication_step(traces):
    reference = traces[0.01]
    assert reference["speed"].max() > 15.0, "the profile should drive the truck well above 50 km/h"
    common = np.arange(0.0, STOP_TIME_S + 1e-9, 0.1)
    ref_speed = sample_at(reference, "speed", common)
    for step in (0.0125, 0.1):
        speed = sample_at(traces[step], "speed", common)
        worst = np.max(np.abs(speed - ref_speed))
        # The physics runs at its own 1 ms step whatever the communication step, and the pedal steps fall on
        # communication points at every step size, so the traces agree to rounding.
        assert worst < 1e-6, f"{step} s steps differ from 10 ms steps by {worst} m/s"
        gear = sample_at(traces[step], "gear", common)
        assert np.array_equal(gear, sample_at(reference, "gear", common))


def sample_at(result, name, times):
    """Values of `name` at exactly the given times (the result must have a row at each of them)."""
    index = {round(t * 1e6): i for i, t in enumerate(result["time"])}
    rows = [index[round(t * 1e6)] for t in times]
    return result[name][rows]


def test_two_instances_side_by_side_each_equal_their_own_single_run(vehicle_fmu, tmp_path):
    configs = [{"mass": 40000.0, "engine": 1}, {"mass": 20000.0, "engine": 2}]
    singles = [simulate(vehicle_fmu, 0.01, cfg) for cfg in configs]

    md = read_model_description(str(vehicle_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    from fmpy import extract
    unzipdir = extract(str(vehicle_fmu), str(tmp_path / "unzipped"))
    slaves = []
    for i, cfg in enumerate(configs):
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"truck{i}")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=STOP_TIME_S)
        slave.setReal([vr["mass"]], [cfg["mass"]])
        slave.setInteger([vr["engine"]], [cfg["engine"]])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slaves.append(slave)

    profile = pedal_profile()
    step = 0.01
    n_steps = int(round(STOP_TIME_S / step))
    speeds = [np.zeros(n_steps + 1) for _ in slaves]
    for k in range(n_steps + 1):
        t = k * step
        for i, slave in enumerate(slaves):
            speeds[i][k] = slave.getReal([vr["speed"]])[0]
        if k == n_steps:
            break
        gas, brake = pedal_at(profile, t)
        for slave in slaves:
            slave.setReal([vr["accelerator_pedal"], vr["brake_pedal"]], [gas, brake])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    for slave in slaves:
        slave.terminate()
        slave.freeInstance()

    times = np.arange(n_steps + 1) * step
    for i, single in enumerate(singles):
        expected = sample_at(single, "speed", times)
        worst = np.max(np.abs(speeds[i] - expected))
        assert worst < 1e-6, f"instance {i} differs from its single run by {worst} m/s"
    assert np.max(np.abs(speeds[0] - speeds[1])) > 1.0, "different parameters should give different traces"


def pedal_at(profile, t):
    """The pedals in force at time t (right-hand value at a step), as fmpy applies them."""
    rows = profile[profile["time"] <= t + 1e-9]
    last = rows[-1]
    return float(last["accelerator_pedal"]), float(last["brake_pedal"])
