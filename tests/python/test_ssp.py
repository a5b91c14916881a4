"""`fmu-tools ssp export` and `fmu-tools run X.ssp`: the ARB transient (16 L, MPC) exported as an SSP 1.0 package
runs in libcosim and Ecos (loading the package: SystemStructure.ssd, the FMUs, the .ssv parameter sets, the cycle-source
FMU) and in our master, and their speed traces agree: RMSSE within 0.05 km/h of each other; through the package our
master gives the scenario run's figure.

Step orders: libcosim steps every due component from t with the inputs as they were at t (Jacobi); our master
steps the components in the package's order at each tick, each with the latest outputs (driver, vehicle, cycle:
the vehicle integrating [t, t + h] gets the pedals of the driver's sample at t, one base step sooner than in
libcosim). The cycle source is last, so the driver at t gets the cycle at t in both."""

import csv
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from conftest import REPO_ROOT, fmu_path
from cosim_loop import read_cycle
from test_libcosim import KMH, RECORD_S, our_rmsse_kmh
from test_reference_fmus import fmu_tools

libcosim_execution = pytest.importorskip("libcosimpy.CosimExecution")
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402

SCENARIO = REPO_ROOT / "tools" / "scenarios" / "arb_transient_dc16.toml"


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ssp") / "arb_transient_dc16.ssp"
    ran = subprocess.run(
        [str(fmu_tools()), "ssp", "export", str(SCENARIO), str(out), "--controller", "mpc",
         "--fmu-dir", str(fmu_path("Driver").parent)],
        capture_output=True, text=True, timeout=300,
    )
    assert ran.returncode == 0, ran.stderr
    return out


def test_the_package_holds_what_libcosim_reads(exported):
    with zipfile.ZipFile(exported) as package:
        names = set(package.namelist())
        ssd = package.read("SystemStructure.ssd").decode()
        vehicle = package.read("resources/vehicle.ssv").decode()
        driver = package.read("resources/driver.ssv").decode()
    assert {"SystemStructure.ssd", "resources/Driver.fmu", "resources/Vehicle.fmu", "resources/CycleSource.fmu"} <= names
    for prefix in ("ssd:", "ssc:", "ssv:", "osp:"):
        assert f'xmlns:{prefix[:-1]}="' in ssd
    assert '<osp:FixedStepAlgorithm baseStepSize="0.01"/>' in ssd
    assert '<osp:StepSizeHint value="0.02"/>' in ssd
    # The enumerations by their Integer twins: libcosim drops Enumeration variables.
    assert '<ssv:Parameter name="engine_item"><ssv:Integer value="2"/></ssv:Parameter>' in vehicle
    assert '<ssv:Parameter name="controller_item"><ssv:Integer value="3"/></ssv:Parameter>' in driver
    assert "ssv:Enumeration" not in vehicle + driver


def rmsse_kmh(time_s, speed_mps, desired_mps) -> float:
    on_grid = np.isclose(np.mod(time_s + 1e-9, RECORD_S), 0.0, atol=1e-6)
    error = (np.asarray(speed_mps)[on_grid] - np.asarray(desired_mps)[on_grid]) * KMH
    return float(np.sqrt(np.mean(error ** 2)))


def libcosim_trace(ssp: Path):
    execution = libcosim_execution.CosimExecution.from_ssp_file(str(ssp))
    vehicle = execution.slave_index_from_instance_name("vehicle")
    cycle = execution.slave_index_from_instance_name("cycle")
    speed = {v.name.decode(): v.reference for v in execution.slave_variables(vehicle)}["speed"]
    desired = {v.name.decode(): v.reference for v in execution.slave_variables(cycle)}["desired_speed"]
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer)
    duration_s = read_cycle("arb_transient").duration_s
    per_row = int(round(RECORD_S / 0.01))
    times, speeds, desireds = [0.0], [0.0], [0.0]
    for row in range(1, int(round(duration_s / RECORD_S)) + 1):
        assert execution.step(per_row), f"libcosim failed before t = {row * RECORD_S} s"
        times.append(row * RECORD_S)
        speeds.append(observer.last_real_values(vehicle, [speed])[0])
        desireds.append(observer.last_real_values(cycle, [desired])[0])
    return np.array(times), np.array(speeds), np.array(desireds)


def our_trace(ssp: Path, tmp_path: Path):
    ran = subprocess.run(
        [str(fmu_tools()), "run", str(ssp), "--out", str(tmp_path)], capture_output=True, text=True, timeout=600
    )
    assert ran.returncode == 0, ran.stderr
    with open(tmp_path / ssp.stem / "trace.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    column = lambda name: np.array([float(r[name]) for r in rows])  # noqa: E731
    return column("time"), column("vehicle.speed"), column("cycle.desired_speed")


def test_exported_arb_transient_runs_alike_in_libcosim_and_our_master(exported, tmp_path):
    t_ours, v_ours, d_ours = our_trace(exported, tmp_path)
    t_lib, v_lib, d_lib = libcosim_trace(exported)
    ours, theirs = rmsse_kmh(t_ours, v_ours, d_ours), rmsse_kmh(t_lib, v_lib, d_lib)
    scenario = our_rmsse_kmh(tmp_path, "mpc")
    print(f"exported ARB transient, 16 L, mpc: RMSSE libcosim {theirs:.3f} km/h, fmu-tools run X.ssp {ours:.3f} "
          f"km/h, the scenario run {scenario:.3f} km/h")
    assert t_ours[-1] == pytest.approx(t_lib[-1])
    assert abs(theirs - ours) <= 0.05
    # Through the package our master runs the scenario's very trace: the cycle source is read at the instants the
    # scenario's sources are, and it steps after the FMUs it feeds.
    assert ours == pytest.approx(scenario, abs=1e-9)


def ecos_rmsse_kmh(ssp: Path) -> float:
    ecospy = pytest.importorskip("ecospy", reason="ecospy (Ecos) does not load here: it needs Debian's libtbb12")
    sim = ecospy.EcosSimulation(step_size=0.01, ssp_path=str(ssp))
    # Ecos applies the parameter sets of the name init is given (the export names every set so).
    sim.init(parameter_set="initial_values")
    assert (sim.get_integer("vehicle::engine_item"), sim.get_integer("driver::controller_item")) == (2, 3)
    per_row = int(round(RECORD_S / 0.01))
    errors = [0.0]
    for _ in range(int(round(read_cycle("arb_transient").duration_s / RECORD_S))):
        sim.step(per_row)
        errors.append((sim.get_real("vehicle::speed") - sim.get_real("cycle::desired_speed")) * KMH)
    sim.terminate()
    return float(np.sqrt(np.mean(np.square(errors))))


def test_exported_arb_transient_runs_in_ecos_with_the_engine_and_controller_set(exported, tmp_path):
    # Ecos (ecospy) also reads no Enumeration variable: the twins carry the 16 L engine and the MPC.
    theirs = ecos_rmsse_kmh(exported)
    scenario = our_rmsse_kmh(tmp_path, "mpc")
    print(f"exported ARB transient, 16 L, mpc: RMSSE Ecos {theirs:.3f} km/h, the scenario run {scenario:.3f} km/h")
    assert abs(theirs - scenario) <= 0.05


@pytest.mark.parametrize("option", [["--controller", "pid"], ["--set", "vehicle.mass=20000"]])
def test_run_of_a_package_refuses_the_scenario_options(exported, tmp_path, option):
    ran = subprocess.run(
        [str(fmu_tools()), "run", str(exported), *option, "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=60,
    )
    assert ran.returncode != 0
    assert "--cycle, --controller and --set apply to scenarios" in ran.stderr
    assert not any(tmp_path.iterdir()), "nothing written"


def test_export_refuses_what_a_package_cannot_carry(tmp_path):
    # A [[source]] signal has no component to come from.
    scenario = tmp_path / "with_source.toml"
    scenario.write_text(SCENARIO.read_text() + '\n[[source]]\ntarget = "vehicle.road_grade"\nconstant = 0.01\n')
    ran = subprocess.run(
        [str(fmu_tools()), "ssp", "export", str(scenario), str(tmp_path / "x.ssp"),
         "--fmu-dir", str(fmu_path("Driver").parent)],
        capture_output=True, text=True, timeout=120, cwd=REPO_ROOT,
    )
    assert ran.returncode != 0
    assert "[[source]]" in ran.stderr


def test_cycle_source_fmu_outputs_the_cycle_in_fmpy_and_in_our_master(tmp_path):
    # The packaged CycleSource.fmu runs the ARB transient (its resources/cycle.csv) on its own: fmpy and
    # `fmu-tools simulate` give the cycle, interpolated, and its preview at k x preview_step (0.5 s).
    fmu = fmu_path("CycleSource")
    reference = fmpy.simulate_fmu(str(fmu), stop_time=60.0, step_size=0.1, output_interval=0.1)
    out = tmp_path / "ours.csv"
    ran = subprocess.run(
        [str(fmu_tools()), "simulate", str(fmu), "--stop-time", "60", "--step-size", "0.1", "--output-file", str(out)],
        capture_output=True, text=True, timeout=60,
    )
    assert ran.returncode == 0, ran.stderr
    with open(out, newline="") as file:
        rows = list(csv.DictReader(file))
    cycle = read_cycle("arb_transient")
    t = reference["time"]
    assert np.max(np.abs(reference["desired_speed"] - cycle.speed_at(t))) < 1e-12
    assert np.max(np.abs(reference["desired_speed_ahead_10"] - cycle.speed_at(t + 5.0))) < 1e-12
    for name in ("desired_speed", "desired_speed_ahead_3", "road_grade"):
        ours = np.array([float(r[name]) for r in rows])
        assert np.max(np.abs(ours - reference[name])) == 0.0, name
