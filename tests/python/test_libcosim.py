"""Our FMUs in libcosim (libcosimpy from PyPI), an OSP master that reads only Real, Integer, Boolean and String
variables: it drops every Enumeration variable while loading the model description (a warning "FMI 2.0
Enumeration variable type not supported ... will be ignored"), so `engine`, `model` and `controller` are not there
for it. The FMUs carry an Integer twin of each settable enumeration (`engine_item`, `model_item`,
`fault_stop_kind_item`, `controller_item`: the same setting, its own value reference); this test sets the 16 L
engine and the MPC through the OSP system structure and checks that they take effect: the ARB transient's RMSSE is
our master's within 0.05 km/h (and far from the 9 L truck's and the PID's figures).

Step order: libcosim's fixed-step algorithm steps every due FMU from t with the inputs as they were at t (the
driver's pedals reach the vehicle one step later than in our master, which steps the driver first and hands the
vehicle the pedals of the driver's sample at t: docs/master.md). The desired speed and its preview are set each
base step through an override manipulator at the cycle's value at t (our master's sources give the same values)."""

import csv
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import REPO_ROOT, fmu_path
from cosim_loop import read_cycle
from test_reference_fmus import fmu_tools

libcosim_execution = pytest.importorskip("libcosimpy.CosimExecution")
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402

# libcosim logs each FMI call at debug level: warnings and errors only.
log_output_level(CosimLogLevel.WARNING)

KMH = 3.6
BASE_STEP_S = 0.01
RECORD_S = 0.02
SCENARIO = REPO_ROOT / "tools" / "scenarios" / "arb_transient_dc16.toml"

# arb_transient_dc16.toml's parameters, by the names libcosim sees (the enumerations' Integer twins).
DRIVER = {"controller_item": ("Integer", 3), "sample_time": ("Real", 0.02), "ff_engine_max_torque": ("Real", 3500.0),
          "ff_engine_max_power": ("Real", 537.0), "ff_engine_motoring_torque": ("Real", -213.0)}
VEHICLE = {"engine_item": ("Integer", 2), "mass": ("Real", 40000.0)}
CONNECTIONS = [
    ("vehicle", "speed", "driver", "speed"),
    ("vehicle", "gear", "driver", "gear"),
    ("vehicle", "engine_speed", "driver", "engine_speed"),
    ("driver", "accelerator_pedal", "vehicle", "accelerator_pedal"),
    ("driver", "brake_pedal", "vehicle", "brake_pedal"),
]


def initial_values(values: dict) -> str:
    return "".join(
        f'<InitialValue variable="{name}"><{kind} value="{value}"/></InitialValue>'
        for name, (kind, value) in values.items()
    )


def osp_system_structure(directory: Path, driver: Path, vehicle: Path, driver_values: dict, vehicle_values: dict):
    connections = "".join(
        f'<VariableConnection><Variable simulator="{a}" name="{x}"/><Variable simulator="{b}" name="{y}"/>'
        "</VariableConnection>"
        for a, x, b, y in CONNECTIONS
    )
    for fmu in (driver, vehicle):
        link = directory / fmu.name
        if not link.exists():
            link.symlink_to(fmu)
    path = directory / "OspSystemStructure.xml"
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">'
        f"<StartTime>0.0</StartTime><BaseStepSize>{BASE_STEP_S}</BaseStepSize><Algorithm>fixedStep</Algorithm>"
        "<Simulators>"
        f'<Simulator name="driver" source="{driver.name}" stepSize="0.02"><InitialValues>'
        f"{initial_values(driver_values)}</InitialValues></Simulator>"
        f'<Simulator name="vehicle" source="{vehicle.name}" stepSize="0.01"><InitialValues>'
        f"{initial_values(vehicle_values)}</InitialValues></Simulator>"
        f"</Simulators><Connections>{connections}</Connections></OspSystemStructure>\n"
    )
    return path


def libcosim_rmsse_kmh(tmp_path: Path, driver_values: dict, vehicle_values: dict) -> float:
    """The ARB transient in libcosim: RMSSE over the rows at every 0.02 s from 0 to the cycle's end."""
    driver_fmu, vehicle_fmu = fmu_path("Driver"), fmu_path("Vehicle")
    config = osp_system_structure(tmp_path, driver_fmu, vehicle_fmu, driver_values, vehicle_values)
    execution = libcosim_execution.CosimExecution.from_osp_config_file(str(config))
    driver = execution.slave_index_from_instance_name("driver")
    vehicle = execution.slave_index_from_instance_name("vehicle")
    names = {v.name.decode(): v.reference for v in execution.slave_variables(driver)}
    speed_vr = {v.name.decode(): v.reference for v in execution.slave_variables(vehicle)}["speed"]

    md = read_model_description(str(driver_fmu))
    preview_step_s = float(next(v.start for v in md.modelVariables if v.name == "preview_step"))
    preview = sorted((n for n in names if n.startswith("desired_speed_ahead_")), key=lambda n: int(n.rsplit("_", 1)[1]))
    feed_vrs = [names["desired_speed"]] + [names[n] for n in preview]
    offsets_s = np.array([0.0] + [int(n.rsplit("_", 1)[1]) * preview_step_s for n in preview])

    cycle = read_cycle("arb_transient")
    override = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    assert execution.add_manipulator(override)
    assert execution.add_observer(observer)

    steps = int(round(cycle.duration_s / BASE_STEP_S))
    per_row = int(round(RECORD_S / BASE_STEP_S))
    errors = []
    for step in range(steps + 1):
        t = step * BASE_STEP_S
        if step % per_row == 0 and step > 0:
            speed = observer.last_real_values(vehicle, [speed_vr])[0]
            errors.append((speed - cycle.speed_at(t)) * KMH)
        if step == steps:
            break
        override.slave_real_values(driver, feed_vrs, [float(v) for v in cycle.speed_at(t + offsets_s)])
        assert execution.step(), f"libcosim failed at t = {t} s"
    # The t = 0 row: the truck stands and the cycle starts at 0, a zero error in both masters.
    errors.insert(0, 0.0)
    return float(np.sqrt(np.mean(np.square(errors))))


def our_rmsse_kmh(tmp_path: Path, controller: str) -> float:
    out = tmp_path / "ours"
    ran = subprocess.run(
        [str(fmu_tools()), "run", str(SCENARIO), "--controller", controller, "--out", str(out),
         "--fmu-dir", str(fmu_path("Driver").parent)],
        capture_output=True, text=True, timeout=600,
    )
    assert ran.returncode == 0, ran.stderr
    # From the trace, as the other masters' figures are taken: the RMS of the error on the rows every 0.02 s (the
    # metrics' `rmsse_kmh` is that of the J2951 10 Hz smoothed traces, another figure).
    with open(next(out.rglob("trace.csv")), newline="") as file:
        rows = list(csv.DictReader(file))
    error = np.array([float(r["vehicle.speed"]) - float(r["desired_speed"]) for r in rows]) * KMH
    return float(np.sqrt(np.mean(np.square(error))))


def test_integer_twins_are_what_libcosim_sees_of_the_enumerations(tmp_path):
    config = osp_system_structure(tmp_path, fmu_path("Driver"), fmu_path("Vehicle"), {}, {})
    execution = libcosim_execution.CosimExecution.from_osp_config_file(str(config))
    seen = {v.name.decode() for v in execution.slave_variables(execution.slave_index_from_instance_name("vehicle"))}
    assert "engine" not in seen  # libcosim drops the Enumeration
    assert {"engine_item", "model_item", "fault_stop_kind_item"} <= seen
    seen = {v.name.decode() for v in execution.slave_variables(execution.slave_index_from_instance_name("driver"))}
    assert "controller" not in seen and "controller_item" in seen


def test_arb_transient_dc16_mpc_in_libcosim_gives_our_masters_rmsse(tmp_path):
    ours = our_rmsse_kmh(tmp_path, "mpc")
    theirs = libcosim_rmsse_kmh(tmp_path, DRIVER, VEHICLE)
    print(f"ARB transient, 16 L, mpc: RMSSE libcosim {theirs:.3f} km/h, fmu-tools {ours:.3f} km/h")
    assert abs(theirs - ours) <= 0.05, f"libcosim {theirs:.3f} km/h, our master {ours:.3f} km/h"
    # The choices took effect: without the twins libcosim runs the defaults (9 L engine, PID), a figure far off.
    defaults = {k: v for k, v in DRIVER.items() if k != "controller_item"}
    untouched = libcosim_rmsse_kmh(tmp_path, defaults, {"mass": VEHICLE["mass"]})
    print(f"the same without engine_item and controller_item: {untouched:.3f} km/h")
    assert abs(untouched - ours) > 1.0, f"{untouched:.3f} km/h without the twins, {ours:.3f} with them"
