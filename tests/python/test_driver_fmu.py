"""Driver.fmu under fmpy: validation, and coupled with Vehicle.fmu in a plain Python loop (cosim_loop.py) on the
thesis's step test, the ARB transient and the neutral-stuck fault, for each controller that follows the desired
speed (the items of its `controller` enumeration: PID, PI + feed-forward, MPC)."""

import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import REPO_ROOT, fmu_path
from cosim_loop import THESIS_STEPS, cosimulate, read_cycle, thesis_step_test
from drive_figures import foot_transfer_gaps_s, largest_pedal_rates, step_figures, summary
from fmu_checks import fmutool_check_output


def controller_items():
    """The items of the driver's `controller` enumeration (name, description), read from its model description
    (the committed one, which the drift test keeps equal to what the FMU ships)."""
    root = ET.parse(REPO_ROOT / "modelDescription" / "Driver.xml").getroot()
    declared = next(v for v in root.iter("ScalarVariable") if v.get("name") == "controller")[0].get("declaredType")
    simple_type = next(t for t in root.iter("SimpleType") if t.get("name") == declared)
    return [(item.get("name"), item.get("description", "")) for item in simple_type.iter("Item")]


# The controllers that follow the desired speed: an open-loop one (`hold`) says so at the start of its description.
CONTROLLERS = [name for name, description in controller_items() if not description.startswith("Open loop")]
assert {"pid", "pi_ff", "mpc"} <= set(CONTROLLERS), CONTROLLERS

FOOT_TRANSFER_S = 0.4
PRESS_RATE, RELEASE_RATE = 100.0, 200.0
REACTION_S, STUCK_S = 0.16, 2.0
HUMAN = {"foot_transfer_time": FOOT_TRANSFER_S, "pedal_press_rate": PRESS_RATE,
         "pedal_release_rate": RELEASE_RATE, "reaction_time": REACTION_S}


@pytest.fixture(scope="session")
def driver_fmu():
    return fmu_path("Driver")


def driver_parameters(controller):
    # The PI + feed-forward runs with the same human limits on, so both are judged as human drivers; its
    # default (human_limits off, the thesis's internal driver) is covered by the pedal-overlap check alone.
    parameters = {"controller": controller, **HUMAN}
    if controller == "pi_ff":
        parameters["human_limits"] = True
    return parameters


def test_fmpy_validate_reports_no_problem(driver_fmu):
    assert validate_fmu(str(driver_fmu)) == []


def test_fmutool_check_passes(driver_fmu, tmp_path):
    output = fmutool_check_output(driver_fmu, tmp_path)
    assert "No semantic error" in output and "ERROR" not in output, output


RUNS = {}


def run(name, controller, driver_fmu, vehicle_fmu, tmp_path_factory):
    key = (name, controller)
    if key not in RUNS:
        tmp = tmp_path_factory.mktemp(f"{name}_{controller}")
        if name == "step_test":
            cycle, vehicle = thesis_step_test(), {"engine": "dc16", "mass": 40000.0}
        elif name == "arb_transient":
            cycle, vehicle = read_cycle("arb_transient"), {"engine": "dc16", "mass": 40000.0}
        elif name == "neutral_fault":
            cycle = thesis_step_test()
            vehicle = {"engine": "dc16", "mass": 40000.0, "fault_neutral_start_time": 140.0,
                       "fault_neutral_duration": 8.0}
        RUNS[key] = cosimulate(driver_fmu, vehicle_fmu, cycle, tmp, driver_parameters(controller), vehicle)
        figures_dir = Path(os.environ.get("FIGURES_DIR", tmp))
        figures_dir.mkdir(parents=True, exist_ok=True)
        report = summary(RUNS[key])
        if name != "arb_transient":
            report["steps"] = step_figures(RUNS[key], THESIS_STEPS)
        (figures_dir / f"{name}_{controller}.json").write_text(json.dumps(report, indent=1))
    return RUNS[key]


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("scenario", ["step_test", "arb_transient", "neutral_fault"])
def test_human_limits_hold(scenario, controller, driver_fmu, vehicle_fmu, tmp_path_factory):
    r = run(scenario, controller, driver_fmu, vehicle_fmu, tmp_path_factory)
    both = (r["accelerator_pedal"] > 0) & (r["brake_pedal"] > 0)
    assert not both.any(), f"both pedals pressed at t = {r['time'][both][:5]}"
    gaps = foot_transfer_gaps_s(r)
    assert gaps, "the run should switch pedals at least once"
    # Gaps are measured on the 10 ms record grid, the driver samples every 20 ms.
    assert min(gaps) >= FOOT_TRANSFER_S - 1e-9, f"shortest foot transfer {min(gaps)} s"
    press, release = largest_pedal_rates(r)
    assert press <= PRESS_RATE * (1 + 1e-9) and release <= RELEASE_RATE * (1 + 1e-9), (press, release)
    assert np.all((r["accelerator_pedal"] >= 0) & (r["accelerator_pedal"] <= 100))
    assert np.all((r["brake_pedal"] >= 0) & (r["brake_pedal"] <= 100))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_speed_error_is_below_0_3_kmh_once_settled_after_each_step(controller, driver_fmu, vehicle_fmu,
                                                                  tmp_path_factory):
    r = run("step_test", controller, driver_fmu, vehicle_fmu, tmp_path_factory)
    for step in step_figures(r, THESIS_STEPS):
        assert step["settled_error_kmh"] < 0.3, step


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_the_internal_driver_without_human_limits_never_presses_both_pedals(controller, driver_fmu, vehicle_fmu,
                                                                            tmp_path):
    r = cosimulate(driver_fmu, vehicle_fmu, read_cycle("arb_transient"), tmp_path,
                   {"controller": controller}, {"engine": "dc16"}, stop_time_s=200.0)
    assert not ((r["accelerator_pedal"] > 0) & (r["brake_pedal"] > 0)).any()


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_neutral_fault_no_gas_while_stuck_and_little_overshoot(controller, driver_fmu, vehicle_fmu,
                                                               tmp_path_factory):
    r = run("neutral_fault", controller, driver_fmu, vehicle_fmu, tmp_path_factory)
    t, gear, gas = r["time"], r["gear"], r["accelerator_pedal"]
    fault_from, fault_to = 140.0, 148.0
    in_fault = (t >= fault_from) & (t < fault_to)
    assert np.all(gear[in_fault] == 0), "the fault keeps the gearbox in neutral"
    # A short neutral is a normal shift, so the driver keeps the gas until the stuck time has passed (plus its
    # reaction time and the release at the release rate); from then on, no gas while the gearbox is in neutral.
    knows_at = fault_from + REACTION_S + STUCK_S + 100.0 / RELEASE_RATE + 0.1
    stuck = (t >= knows_at) & (gear == 0) & (t < fault_to + 1.0)
    assert stuck.any()
    assert np.all(gas[stuck] == 0.0), f"gas {gas[stuck].max()} % while stuck in neutral"
    # After the gear is back: overshoot below 2 km/h over what the driver was asked for.
    after = (t >= fault_to) & (t < 175.0)
    overshoot_kmh = np.max(r["speed"][after] - r["desired_speed"][after]) * 3.6
    assert overshoot_kmh < 2.0, overshoot_kmh
    assert gas[after].max() > 0, "the driver presses again once a gear is engaged"


def test_a_driver_sample_time_longer_than_the_communication_step_holds_the_pedals(driver_fmu, vehicle_fmu,
                                                                                   tmp_path):
    # Driver at 100 ms, vehicle (and the record) at 10 ms: the pedals change only on the driver's samples.
    r = cosimulate(driver_fmu, vehicle_fmu, read_cycle("arb_transient"), tmp_path, {"controller": "pid"},
                   {"engine": "dc16"}, driver_step_s=0.1, vehicle_step_s=0.01, stop_time_s=60.0)
    t, gas = r["time"], r["accelerator_pedal"]
    changes = np.nonzero(np.diff(gas) != 0)[0] + 1
    assert len(changes) > 10
    # The record at t holds what was applied over the tick before t, so a sample at k x 100 ms shows one 10 ms
    # tick later.
    sample_times = t[changes] - 0.01
    on_sample = np.abs(np.round(sample_times / 0.1) * 0.1 - sample_times) < 1e-9
    assert on_sample.all(), f"pedals changed between driver samples at {t[changes][~on_sample][:5]}"


def _loop(driver, dvr, vehicle, vvr, t0, steps, desired):
    """Driver and vehicle at 10 ms, exchanging values each step; the pedals and speeds at every step."""
    trace = []
    for k in range(steps):
        t = t0 + k * 0.01
        speed, engine = vehicle.getReal([vvr["speed"], vvr["engine_speed"]])
        gear = vehicle.getInteger([vvr["gear"]])[0]
        ahead = [desired(t + 0.5 * i) for i in range(1, 11)]
        driver.setReal([dvr["speed"], dvr["engine_speed"], dvr["desired_speed"]]
                       + [dvr[f"desired_speed_ahead_{i}"] for i in range(1, 11)],
                       [speed, engine, desired(t)] + ahead)
        driver.setInteger([dvr["gear"]], [gear])
        driver.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        gas, brake = driver.getReal([dvr["accelerator_pedal"], dvr["brake_pedal"]])
        vehicle.setReal([vvr["accelerator_pedal"], vvr["brake_pedal"]], [gas, brake])
        vehicle.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        trace.append((gas, brake, speed))
    return trace


@pytest.mark.parametrize("controller", ["pid", "mpc"])
def test_fmu_state_of_both_fmus_restores_the_closed_loop_bit_for_bit(controller, driver_fmu, vehicle_fmu, tmp_path):
    # fmpy's getFMUstate / setFMUstate / serializeFMUstate / deSerializeFMUstate on the driver and the vehicle
    # together: a master that rolls back or restarts the pair gets the same run again.
    from cosim_loop import _instantiate

    def desired(t):
        return [8.0, 16.0, 22.0, 10.0, 0.0][int(t / 30.0) % 5]

    driver, dvr = _instantiate(driver_fmu, "driver", {"controller": controller}, tmp_path, 200.0)
    vehicle, vvr = _instantiate(vehicle_fmu, "vehicle", {}, tmp_path, 200.0)
    _loop(driver, dvr, vehicle, vvr, 0.0, 5000, desired)
    states = (driver.getFMUstate(), vehicle.getFMUstate())
    serialized = (driver.serializeFMUstate(states[0]), vehicle.serializeFMUstate(states[1]))
    first = _loop(driver, dvr, vehicle, vvr, 50.0, 6000, desired)
    assert any(brake > 0 for _, brake, _ in first), "the stretch after the save brakes"
    driver.setFMUstate(states[0])
    vehicle.setFMUstate(states[1])
    assert _loop(driver, dvr, vehicle, vvr, 50.0, 6000, desired) == first
    driver.freeFMUstate(states[0])
    vehicle.freeFMUstate(states[1])

    fresh_driver, _ = _instantiate(driver_fmu, "fresh_driver", {}, tmp_path, 200.0)
    fresh_vehicle, _ = _instantiate(vehicle_fmu, "fresh_vehicle", {}, tmp_path, 200.0)
    fresh_driver.setFMUstate(fresh_driver.deSerializeFMUstate(serialized[0]))
    fresh_vehicle.setFMUstate(fresh_vehicle.deSerializeFMUstate(serialized[1]))
    assert _loop(fresh_driver, dvr, fresh_vehicle, vvr, 50.0, 6000, desired) == first
    for slave in (driver, vehicle, fresh_driver, fresh_vehicle):
        slave.terminate()
        slave.freeInstance()
