"""Sweeps (tools/sweep, docs/sweeps.md): the shipped example sweep (step test: two truck masses x two parameter
sets x two controllers) gives the same table, to the last digit, run here with two jobs and on a Dask
`LocalCluster` of two worker processes; its parameters reach the runs; a bad spec is refused with its message and a
failed run is reported in the table and the exit code. Then the spec's expansion and checks without any run."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import distributed
import pytest

from conftest import REPO_ROOT, fmu_path
from test_reference_fmus import fmu_tools

sys.path.insert(0, str(REPO_ROOT))
from tools.sweep import SpecError, expand, load_spec  # noqa: E402
from tools.sweep.table import table_rows, write_table  # noqa: E402

EXAMPLE = REPO_ROOT / "tools" / "sweep" / "examples" / "step_test_mass_gains.toml"
STEP_TEST = REPO_ROOT / "tools" / "scenarios" / "step_test.toml"


def run_sweep(spec: Path, out: Path, *options: str) -> subprocess.CompletedProcess:
    """`python -m tools.sweep` as a user runs it, from the repository root."""
    command = [sys.executable, "-m", "tools.sweep", str(spec), "--out", str(out), "--fmu-tools", str(fmu_tools()),
               "--fmu-dir", str(fmu_path("Driver").parent), *options]
    return subprocess.run(command, cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)


def read_table(path: Path) -> list[dict]:
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


@pytest.fixture(scope="module")
def tables(tmp_path_factory) -> tuple[Path, Path]:
    """The example sweep's table run locally and on a two-worker LocalCluster."""
    folder = tmp_path_factory.mktemp("sweep")
    local = run_sweep(EXAMPLE, folder / "local.csv", "--jobs", "2")
    assert local.returncode == 0, local.stderr
    # On the loopback only; no dashboard, and the scheduler's HTTP server (always started) on a free port.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster:
        on_dask = run_sweep(EXAMPLE, folder / "dask.csv", "--dask", cluster.scheduler_address)
    assert on_dask.returncode == 0, on_dask.stderr
    return folder / "local.csv", folder / "dask.csv"


def test_dask_gives_the_local_table(tables):
    local, on_dask = tables
    rows = read_table(local)
    print("".join(f"\n{row}" for row in rows))
    assert len(rows) == 2 * 2 * 2 and all(row["status"] == "completed" for row in rows)
    assert on_dask.read_bytes() == local.read_bytes()


def test_rows_follow_the_spec_order(tables):
    rows = read_table(tables[0])
    keys = [(row["vehicle"], row["parameter_set"], row["controller"]) for row in rows]
    assert keys == [(v, p, c) for v in ("truck_40t", "truck_20t") for p in ("shipped", "soft")
                    for c in ("pid", "pi_ff")]


def test_vehicles_and_parameter_sets_reach_the_runs(tables):
    rows = {(row["vehicle"], row["parameter_set"], row["controller"]): row for row in read_table(tables[0])}
    for controller in ("pid", "pi_ff"):
        shipped, soft = rows["truck_40t", "shipped", controller], rows["truck_40t", "soft", controller]
        assert shipped["j2951.iwr_pct"] != soft["j2951.iwr_pct"], controller
        heavy, light = rows["truck_40t", "shipped", controller], rows["truck_20t", "shipped", controller]
        assert float(light["rmsse_kmh"]) < float(heavy["rmsse_kmh"]), controller


def test_figures_are_the_runs_own(tables, tmp_path):
    """The 40 t truck with the shipped gains is the scenario as it is: the sweep's cells are its metrics.json's."""
    ran = subprocess.run([str(fmu_tools()), "run", str(STEP_TEST), "--controller", "pid", "--out", str(tmp_path),
                          "--fmu-dir", str(fmu_path("Driver").parent)], capture_output=True, text=True, timeout=120)
    assert ran.returncode == 0, ran.stderr
    metrics = json.loads((tmp_path / "step_test" / "pid" / "metrics.json").read_text())["metrics"]
    row = next(row for row in read_table(tables[0])
               if (row["vehicle"], row["parameter_set"], row["controller"]) == ("truck_40t", "shipped", "pid"))
    assert row["rmsse_kmh"] == repr(metrics["rmsse_kmh"])
    assert row["j2951.iwr_pct"] == repr(metrics["j2951"]["iwr_pct"])
    pumping = metrics["pedals"]["accelerator_pumping"]["max_reversals"]
    assert row["pedals.accelerator_pumping.max_reversals"] == str(pumping)


def test_a_bad_spec_is_refused_and_writes_nothing(tmp_path):
    spec = tmp_path / "typo.toml"
    spec.write_text(f'scenarios = ["{STEP_TEST}"]\ncontrolers = ["pid"]\n')
    refused = run_sweep(spec, tmp_path / "table.csv")
    assert refused.returncode == 2
    assert "unknown key controlers" in refused.stderr, refused.stderr
    assert not (tmp_path / "table.csv").exists()


def test_a_failed_run_is_a_row_and_the_exit_code(tmp_path):
    spec = tmp_path / "bad_value.toml"
    spec.write_text(f'scenarios = ["{STEP_TEST}"]\ncontrollers = ["pid"]\n'
                    '[parameter_sets.typo]\ndriver.gas_kp = "soft"\n')
    failed = run_sweep(spec, tmp_path / "table.csv")
    assert failed.returncode == 1, failed.stderr
    (row,) = read_table(tmp_path / "table.csv")
    assert row["status"] == "failed" and row["rmsse_kmh"] == ""
    assert "`gas_kp` is Real" in row["message"], row["message"]
    assert "typo / pid" in failed.stderr


# The spec without running anything.

def write_spec(folder: Path, text: str) -> Path:
    path = folder / "spec.toml"
    path.write_text(text)
    return path


def test_the_cross_product_in_spec_order_with_the_vehicles_settings_first(tmp_path):
    spec = load_spec(write_spec(tmp_path, f"""
scenarios = ["{STEP_TEST}"]
controllers = ["pid", "mpc"]
[vehicles.light]
parameters = {{ mass = 20000.0, engine = "dc16", driver.ff_mass = 20000 }}
[vehicles.heavy]
parameters = {{ mass = 40000.0 }}
[parameter_sets.a]
[parameter_sets.b]
driver.gas_kp = 300
"driver.human_limits" = true
"""))
    tasks = expand(spec)
    assert [(t.vehicle, t.parameter_set, t.controller) for t in tasks] == [
        (v, p, c) for v in ("light", "heavy") for p in ("a", "b") for c in ("pid", "mpc")]
    assert {t.scenario for t in tasks} == {"step_test"}
    light_b = next(t for t in tasks if (t.vehicle, t.parameter_set) == ("light", "b"))
    assert light_b.settings == ("vehicle.mass=20000.0", "vehicle.engine=dc16", "driver.ff_mass=20000",
                                "driver.gas_kp=300", "driver.human_limits=true")


def test_a_vehicle_with_its_own_scenarios_runs_those(tmp_path):
    citybus = REPO_ROOT / "tools" / "scenarios" / "test-vehicles" / "citybus_arb_transient.toml"
    spec = load_spec(write_spec(tmp_path, f"""
scenarios = ["{STEP_TEST}"]
controllers = ["pid"]
[vehicles.truck]
[vehicles.citybus]
scenarios = ["{citybus}"]
parameters = {{ mass = 15000.0 }}
"""))
    assert [(t.vehicle, t.scenario, t.settings) for t in expand(spec)] == [
        ("truck", "step_test", ()), ("citybus", "citybus_arb_transient", ("vehicle.mass=15000.0",))]


def test_without_vehicles_or_parameter_sets_the_scenario_runs_as_it_is(tmp_path):
    spec = load_spec(write_spec(tmp_path, f'scenarios = ["{STEP_TEST}"]\ncontrollers = ["pid"]\n'))
    (task,) = expand(spec)
    assert (task.vehicle, task.parameter_set, task.settings) == ("as_scenario", "as_scenario", ())


def test_scenario_paths_are_relative_to_the_spec(tmp_path):
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "mine.toml").write_text(STEP_TEST.read_text())
    spec = load_spec(write_spec(tmp_path, 'scenarios = ["scenarios/mine.toml"]\ncontrollers = ["pid"]\n'))
    assert spec.scenarios == ((tmp_path / "scenarios" / "mine.toml").resolve(),)


@pytest.mark.parametrize("text, message", [
    ('controllers = ["pid"]\nscenario = ["x.toml"]', "unknown key scenario"),
    ('controllers = ["pid"]\nscenarios = ["missing.toml"]', "missing.toml: no such scenario file"),
    ('scenarios = ["STEP"]', "controllers: missing"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid", "pid"]', "pid listed twice"),
    ('controllers = ["pid"]', "no scenarios"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid"]\n[vehicles.a]\nmass = 1.0', "vehicles.a: unknown key mass"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid"]\n[parameter_sets.a]\ngas_kp = 1', "'gas_kp' names no FMU"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid"]\n[parameter_sets.a]\ndrive.gas_kp = 1',
     "has no FMU 'drive' (its FMUs: driver, vehicle)"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid"]\n[parameter_sets.a]\ndriver.gas_kp = [1, 2]', "is a list"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid"]\n[vehicles.a]\nparameters = { mass = 1.0 }\n'
     '[parameter_sets.b]\nvehicle.mass = 2.0', "vehicle 'a' and parameter set 'b' both set vehicle.mass"),
    ('scenarios = ["STEP"]\ncontrollers = ["pid"]\n[parameter_sets.a]\n"driver.gas_kp" = 1\ndriver.gas_kp = 2',
     "driver.gas_kp is set twice"),
])
def test_a_bad_spec_names_what_is_wrong(tmp_path, text, message):
    with pytest.raises(SpecError) as refused:
        load_spec(write_spec(tmp_path, text.replace("STEP", str(STEP_TEST))))
    assert message in str(refused.value)


def test_a_metric_no_run_has_is_refused_with_the_ones_there_are(tmp_path):
    spec = load_spec(write_spec(tmp_path, f'scenarios = ["{STEP_TEST}"]\ncontrollers = ["pid"]\n'
                                          'metrics = ["rmse", "j2951"]\n'))
    result = {"status": "completed", "message": "", "metrics": {"rmsse_kmh": 1.0, "j2951": {"iwr_pct": 2.0}}}
    with pytest.raises(SpecError, match="'rmse' is in no run's metrics.json; the figures there: j2951.iwr_pct, "
                                        "rmsse_kmh"):
        table_rows(expand(spec), [result], spec.metrics)
    with pytest.raises(SpecError, match="'j2951' is a group of figures, not one: j2951.iwr_pct"):
        table_rows(expand(spec), [result], ("j2951",))


def test_the_table_is_written_whole_with_exact_figures(tmp_path):
    write_table(tmp_path / "t.csv", ["a", "b", "c"], [[0.1 + 0.2, 3, None]])
    write_table(tmp_path / "t.md", ["a", "b", "c"], [[0.1 + 0.2, 3, None]])
    assert (tmp_path / "t.csv").read_text() == "a,b,c\n0.30000000000000004,3,\n"
    assert (tmp_path / "t.md").read_text() == "| a | b | c |\n|---:|---:|---:|\n| 0.300 | 3 |  |\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.md"]  # no temporary file left

