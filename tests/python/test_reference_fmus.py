"""Cross-check of the master on FMUs nobody here wrote: every Reference FMU (FMI 2.0 builds, in
`<repo>/../shared/fixtures/reference-fmus-2.0/`) through `fmu-tools simulate` against fmpy's `simulate_fmu` with the
same step and output interval, judged by `fmpy.cross_check.validate_result` and by the largest difference per
variable, which is 0 for these (both masters make the same FMI calls in the same order)."""

import csv
import os
import re
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.cross_check import validate_result

from conftest import REPO_ROOT

# fmpy's cross_check imports scipy.ndimage.filters, which SciPy deprecates: not this project's warning.
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning:fmpy.cross_check")

REFERENCE_DIR = REPO_ROOT.parent / "shared" / "fixtures" / "reference-fmus-2.0"

# Each case: the FMU (the label unless `fmu` says), the step size and stop time [s] (the default experiment's where
# it has them, fmpy's auto_interval otherwise), the output interval [s] (the step unless `interval` says), start
# values and input rows, the same for both masters.
CASES = {
    "BouncingBall": dict(step=0.01, stop=3.0),
    "Dahlquist": dict(step=0.1, stop=10.0),
    "Feedthrough": dict(step=0.004, stop=2.0),
    "Resource": dict(step=0.002, stop=1.0),
    "Stair": dict(step=0.2, stop=10.0),
    "VanDerPol": dict(step=0.01, stop=20.0),
    # Start values by name (an enumeration by item name on our side) and an input file.
    "VanDerPol mu=3": dict(fmu="VanDerPol", step=0.01, stop=20.0, start={"mu": 3.0}),
    "BouncingBall e=0.5 output interval 0.05": dict(
        fmu="BouncingBall", step=0.01, stop=3.0, interval=0.05, start={"e": 0.5}
    ),
    # A step of 1/64 s is whole microseconds and exact in binary, so both masters interpolate the continuous input
    # at the same instants (at fmpy's 0.30000000000000004 and our 0.3 the interpolations differ in the last bit).
    "Feedthrough with inputs": dict(
        fmu="Feedthrough",
        step=0.015625,
        stop=2.0,
        start={"Float64_fixed_parameter": 1.5},
        # Real continuous interpolated, the discrete ones held; the repeated time 1.0 is a step.
        inputs=(
            ["time", "Float64_continuous_input", "Float64_discrete_input", "Int32_input", "Boolean_input"],
            [
                (0.0, 2.5, 1.0, 3, 0),
                (0.5, -1.0, 2.0, 4, 1),
                (1.0, 0.25, 3.0, 5, 0),
                (1.0, 0.75, -3.0, 6, 1),
                (2.0, 1.75, 4.0, 7, 1),
            ],
        ),
    ),
}


def reference_fmu(name: str) -> Path:
    if not REFERENCE_DIR.is_dir():
        pytest.skip(
            f"{REFERENCE_DIR} is absent (the Reference FMUs come with the project's shared folder beside the "
            "repository, not with a clone): the cross-check with fmpy runs where it is"
        )
    return REFERENCE_DIR / f"{name}.fmu"


def fmu_tools() -> Path:
    """The release fmu-tools (built by `cargo build --release -p fmu-tools`, which tools/test.sh's packaging does)."""
    path = Path(os.environ.get("FMU_TOOLS", REPO_ROOT / "target" / "release" / "fmu-tools"))
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo build --release -p fmu-tools` first")
    return path


def read_result(path: Path, like: np.dtype) -> np.ndarray:
    """Our result CSV (fmpy's layout, String columns quoted) as a structured array with the columns of `like`
    that it has, typed as fmpy types them."""
    with open(path, newline="") as file:
        rows = list(csv.reader(file))
    header, body = rows[0], rows[1:]
    names = [n for n in like.names if n in header]
    columns = [header.index(n) for n in names]
    dtype = [(n, like[n]) for n in names]

    def typed(text: str, kind: np.dtype):
        if kind == np.bool_:
            return text in ("1", "true")
        return kind.type(float(text)) if kind.kind in "iu" else float(text)

    return np.array(
        [tuple(typed(row[c], like[n]) for c, n in zip(columns, names)) for row in body], dtype=dtype
    )


def run_ours(fmu: Path, case: dict, tmp_path: Path, extra=()) -> subprocess.CompletedProcess:
    out = tmp_path / "ours.csv"
    command = [
        str(fmu_tools()),
        "simulate",
        str(fmu),
        "--stop-time",
        str(case["stop"]),
        "--step-size",
        str(case["step"]),
        "--output-interval",
        str(case.get("interval", case["step"])),
        "--output-file",
        str(out),
        *extra,
    ]
    for name, value in case.get("start", {}).items():
        command += ["--start-value", f"{name}={value}"]
    if "inputs" in case:
        header, rows = case["inputs"]
        with open(tmp_path / "input.csv", "w", newline="") as file:
            writer = csv.writer(file)
            writer.writerow(header)
            writer.writerows(rows)
        command += ["--input-file", str(tmp_path / "input.csv")]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def run_fmpy(fmu: Path, case: dict) -> np.ndarray:
    signals = None
    if "inputs" in case:
        header, rows = case["inputs"]
        types = [np.float64, np.float64, np.float64, np.int32, np.bool_]
        signals = np.array(rows, dtype=list(zip(header, types)))
    return fmpy.simulate_fmu(
        str(fmu),
        fmi_type="CoSimulation",
        stop_time=case["stop"],
        step_size=case["step"],
        output_interval=case.get("interval", case["step"]),
        start_values=case.get("start", {}),
        input=signals,
    )


@pytest.mark.parametrize("label", list(CASES))
def test_reference_fmu_gives_fmpys_result(label, tmp_path):
    case = CASES[label]
    fmu = reference_fmu(case.get("fmu", label))
    reference = run_fmpy(fmu, case)
    ran = run_ours(fmu, case, tmp_path)
    assert ran.returncode == 0, ran.stderr
    ours = read_result(tmp_path / "ours.csv", reference.dtype)

    assert ours.dtype.names == reference.dtype.names, "the recorded variables differ from fmpy's"
    assert len(ours) == len(reference), (
        f"{len(ours)} rows, fmpy {len(reference)}: ours end at t = {ours['time'][-1]}, "
        f"fmpy's at {reference['time'][-1]}"
    )
    # fmpy's result ends where the FMU ended the run (Stair: at 9 s of 10), so that is the stop time judged.
    problem = validate_result(ours, reference, 0.0, float(reference["time"][-1]))
    assert problem is None, problem
    # The time grids agree to rounding only: fmpy computes the n-th point as n * interval in binary floating point
    # (3 * 0.1 = 0.30000000000000004), this master counts whole microseconds and writes the decimal (0.3).
    assert np.max(np.abs(ours["time"] - reference["time"])) <= 1e-12
    largest = {
        name: float(np.max(np.abs(ours[name].astype(float) - reference[name].astype(float))))
        for name in reference.dtype.names[1:]
    }
    assert all(d == 0.0 for d in largest.values()), f"largest difference per variable: {largest}"


def test_stair_records_the_last_successful_time(tmp_path):
    # Stair's fmi2DoStep at 8.8 s returns fmi2Discard: fmpy (and fmusim) record (9.0, 10) as the last row.
    case = CASES["Stair"]
    ran = run_ours(reference_fmu("Stair"), case, tmp_path)
    assert ran.returncode == 0, ran.stderr
    assert "fmi2Terminated" in ran.stderr
    with open(tmp_path / "ours.csv") as file:
        last = file.read().splitlines()[-1]
    assert last == "9.0,10"


def test_inputs_are_set_before_the_t0_row(tmp_path):
    # The t = 0 row shows the output that the input of t = 0 gives (set in initialization mode), as fmpy's does.
    case = CASES["Feedthrough with inputs"]
    ran = run_ours(reference_fmu("Feedthrough"), case, tmp_path)
    assert ran.returncode == 0, ran.stderr
    with open(tmp_path / "ours.csv", newline="") as file:
        first = next(csv.DictReader(file))
    assert float(first["Float64_continuous_output"]) == 2.5
    assert int(first["Int32_output"]) == 3


def test_string_outputs_and_shortest_floats_are_written(tmp_path):
    ran = run_ours(reference_fmu("Feedthrough"), dict(step=0.5, stop=1.0), tmp_path)
    assert ran.returncode == 0, ran.stderr
    with open(tmp_path / "ours.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert rows[0]["String_output"] == "Set me!"
    # BouncingBall at rest: the denormal-range height fmpy prints as 2.2250738585072014e-308.
    ran = run_ours(reference_fmu("BouncingBall"), CASES["BouncingBall"], tmp_path)
    assert ran.returncode == 0, ran.stderr
    last = (tmp_path / "ours.csv").read_text().splitlines()[-1]
    assert last == "3.0,2.2250738585072014e-308,0.0"


def test_enumeration_start_value_by_item_name(tmp_path):
    # Feedthrough's Enumeration_input (items Option 1, Option 2) set by item name reaches its output.
    fmu = reference_fmu("Feedthrough")
    case = dict(step=0.5, stop=1.0)
    ran = run_ours(fmu, case, tmp_path, ["--start-value", "Enumeration_input=Option 2"])
    assert ran.returncode == 0, ran.stderr
    with open(tmp_path / "ours.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert {row["Enumeration_output"] for row in rows} == {"2"}
    unknown = run_ours(fmu, case, tmp_path, ["--start-value", "Enumeration_input=Option 9"])
    assert unknown.returncode != 0
    assert "Enumeration_input" in unknown.stderr


def test_default_experiment_and_standard_output(tmp_path):
    # No options: the default experiment (BouncingBall: stop 3 s, step 0.01 s), the result on standard output.
    fmu = reference_fmu("BouncingBall")
    ran = subprocess.run([str(fmu_tools()), "simulate", str(fmu)], capture_output=True, text=True, timeout=120)
    assert ran.returncode == 0, ran.stderr
    lines = ran.stdout.splitlines()
    assert lines[0] == '"time","h","v"'
    assert len(lines) == 1 + 301
    assert lines[-1].startswith("3.0,")


def test_output_variables_plot_call_log_and_fmi_logging(tmp_path):
    fmu = reference_fmu("Feedthrough")
    case = dict(step=0.5, stop=1.0)
    ran = run_ours(
        fmu,
        case,
        tmp_path,
        [
            "--output-variables",
            "Int32_output,Boolean_output",
            "--plot",
            str(tmp_path / "plot.png"),
            "--log-calls",
            str(tmp_path / "calls.log"),
            "--fmi-logging",
        ],
    )
    assert ran.returncode == 0, ran.stderr
    header = (tmp_path / "ours.csv").read_text().splitlines()[0]
    assert header == '"time","Int32_output","Boolean_output"'
    assert (tmp_path / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    calls = (tmp_path / "calls.log").read_text()
    for call in ("fmi2Instantiate", "fmi2ExitInitializationMode", "fmi2DoStep", "fmi2FreeInstance"):
        assert call in calls


def test_model_exchange_only_fmu_is_refused_with_a_clear_message(tmp_path):
    # BouncingBall with its <CoSimulation> element taken out of the model description.
    source = reference_fmu("BouncingBall")
    me_only = tmp_path / "BouncingBallME.fmu"
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(me_only, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                stripped = re.sub(r"<CoSimulation\b.*?</CoSimulation>", "", text, flags=re.S)
                assert "<CoSimulation" not in stripped and "<ModelExchange" in stripped
                data = stripped.encode()
            zout.writestr(item, data)
    ran = subprocess.run(
        [str(fmu_tools()), "simulate", str(me_only)], capture_output=True, text=True, timeout=120
    )
    assert ran.returncode != 0
    assert "model-exchange FMU" in ran.stderr
    assert "co-simulation FMUs only" in ran.stderr
    # It names the tool that integrates model exchange.
    assert "fmpy simulate" in ran.stderr
