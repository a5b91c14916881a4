//! The tuning's closed-loop runs on a Dask cluster (`fmu-tools calibrate --dask ADDRESS`).
//!
//! Each tuning search starts a bridge, `python -m tools.sweep.tuning_bridge` (docs/calibration.md), and speaks
//! JSON lines with it: first the files a worker needs (the driver copy being tuned, the vehicle FMU, the
//! calibration cycles), which the bridge sends to every worker once, then one request per candidate, its runs
//! on every calibration cycle, answered with one [`TableRow`] each. A worker runs each as `fmu-tools
//! tuning-run TASK.json` ([`run_task`]), the same closed loop as a local run, so both give the same rows to
//! the last digit and the same tuned values.
//!
//! A run that fails is a bad candidate, as in a local tuning; a scheduler that cannot be reached, a lost bridge
//! or a worker without `fmu-tools` is [`CalibrationError::Dask`], which stops the calibration.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use drive_metrics::cycle::DriveCycle;
use fmi_host::cosim::ParameterValue;
use serde::{Deserialize, Serialize};

use crate::closed_loop::{ClosedLoop, CycleSpan, DriverSetup, TableRow};
use crate::interface::InterfaceMap;
use crate::CalibrationError;

/// The bridge's module, run from [`DaskTarget::python_root`].
const BRIDGE_MODULE: &str = "tools.sweep.tuning_bridge";
/// The bridge's file under [`DaskTarget::python_root`].
pub const BRIDGE_SCRIPT: &str = "tools/sweep/tuning_bridge.py";
/// How long the bridge may take to close after its input ends before it is stopped.
const BRIDGE_CLOSE_TIMEOUT: Duration = Duration::from_secs(10);
/// How much of the bridge's error stream a failure quotes.
const STDERR_TAIL_LINES: usize = 5;

/// Where the tuning's runs go and what runs them there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DaskTarget {
    /// The Dask scheduler (`tcp://HOST:8786`).
    pub address: String,
    /// The Python with `dask` and `distributed` that runs the bridge on this machine.
    pub python: PathBuf,
    /// The folder holding `tools/sweep` (this repository), where the bridge starts.
    pub python_root: PathBuf,
    /// The `fmu-tools` binary on the workers (the same path on every one).
    pub worker_fmu_tools: PathBuf,
}

/// What a worker needs to rebuild a closed loop: the driver copy's archive, the vehicle FMU and the map.
#[derive(Debug, Clone)]
pub struct LoopSources {
    /// The driver's `.fmu` archive.
    pub driver_archive: Arc<Vec<u8>>,
    /// The vehicle FMU's file.
    pub vehicle: PathBuf,
    /// The interface map the vehicle was calibrated with.
    pub map: InterfaceMap,
}

/// One run as a worker is given it: files by path on the worker, the span, the driver's setup.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTask {
    /// The driver FMU.
    pub driver: PathBuf,
    /// The vehicle FMU.
    pub vehicle: PathBuf,
    /// The interface map, resolved against the vehicle there.
    pub map: InterfaceMap,
    /// The cycle's CSV (`time_s,speed_mps,grade`); the run's cycle is named after its file stem.
    pub cycle: PathBuf,
    /// Simulated time from t = 0 \[s\]; `None`: the whole cycle.
    pub duration_s: Option<f64>,
    /// The setup's name.
    pub setup_name: String,
    /// The setup's parameters, in order.
    pub parameters: Vec<(String, ParameterValue)>,
}

/// What `fmu-tools tuning-run` prints: the row, or why the run failed (a bad candidate, not a broken task).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// The run's figures.
    Row(TableRow),
    /// The run failed: the driver or the vehicle refused the candidate or failed on it.
    Failed(String),
}

/// Runs `task` here: what a worker does for each candidate on each cycle. `Err` is a task that cannot be
/// run at all (a missing or broken file); a run that fails is [`RunOutcome::Failed`].
pub fn run_task(task: &RunTask) -> Result<RunOutcome, CalibrationError> {
    let closed_loop = ClosedLoop::open(&task.driver, &task.vehicle, &task.map)?;
    let cycle = DriveCycle::read_csv(&task.cycle)
        .map_err(|e| CalibrationError::Options(format!("{}: {e}", task.cycle.display())))?;
    let span = CycleSpan {
        cycle: Arc::new(cycle),
        duration_s: task.duration_s,
    };
    let setup = DriverSetup {
        name: task.setup_name.clone(),
        parameters: task.parameters.clone(),
    };
    Ok(match closed_loop.run(&span, &setup) {
        Ok(run) => RunOutcome::Row(TableRow::of(&span, &setup, &run)),
        Err(error) => RunOutcome::Failed(error.to_string()),
    })
}

/// A cycle written as CSV that [`DriveCycle::read_csv`] reads back to the same numbers and name.
fn cycle_csv(cycle: &DriveCycle) -> String {
    let mut text = String::from("time_s,speed_mps,grade\n");
    for ((t, v), g) in cycle.time_s.iter().zip(&cycle.speed_mps).zip(&cycle.grade) {
        // `{}` prints the shortest text that parses back to the same f64.
        text.push_str(&format!("{t},{v},{g}\n"));
    }
    text
}

/// The first line to the bridge: the files by key, on this machine.
#[derive(Serialize)]
struct Files<'a> {
    files: Vec<(&'a str, &'a Path)>,
}

/// A request: one task per calibration cycle; file fields hold the files' keys.
#[derive(Serialize)]
struct Request {
    tasks: Vec<RunTask>,
}

/// The bridge's answer to the files (`ready` or `error`) and to each request (`results`).
#[derive(Deserialize)]
struct Reply {
    #[serde(default)]
    ready: bool,
    #[serde(default)]
    error: Option<String>,
    #[serde(default)]
    results: Vec<TaskResult>,
}

/// One task's result: the worker's outcome, or why the task did not run.
#[derive(Deserialize)]
struct TaskResult {
    #[serde(default)]
    outcome: Option<RunOutcome>,
    #[serde(default)]
    error: Option<String>,
}

struct Bridge {
    child: Child,
    input: Option<ChildStdin>,
    output: BufReader<ChildStdout>,
}

/// A bridge to the cluster for one tuning search: its runs of every calibration cycle, one request at a time.
pub struct RemoteRuns {
    bridge: Mutex<Bridge>,
    /// The spans, in the order of the rows.
    spans: Vec<CycleSpan>,
    map: InterfaceMap,
    address: String,
    /// The driver copy and the cycles as the bridge reads them; its error stream.
    folder: tempfile::TempDir,
}

impl RemoteRuns {
    /// Starts the bridge, sends it the files and waits until the scheduler has them.
    pub fn start(
        target: &DaskTarget,
        sources: &LoopSources,
        spans: &[CycleSpan],
    ) -> Result<Self, CalibrationError> {
        let dask =
            |message: String| CalibrationError::Dask(format!("{}: {message}", target.address));
        let folder = tempfile::tempdir()
            .map_err(|e| dask(format!("cannot make a folder for the bridge's files: {e}")))?;
        let write = |name: &str, bytes: &[u8]| -> Result<PathBuf, CalibrationError> {
            let path = folder.path().join(name);
            std::fs::write(&path, bytes)
                .map_err(|e| dask(format!("cannot write {}: {e}", path.display())))?;
            Ok(path)
        };
        let driver = write("Driver.fmu", &sources.driver_archive)?;
        let mut cycles = Vec::new();
        for (index, span) in spans.iter().enumerate() {
            // Each in a folder of its own, so that two cycles of one name stay two files.
            std::fs::create_dir_all(folder.path().join(format!("cycle{index}")))
                .map_err(|e| dask(format!("cannot make the cycles' folder: {e}")))?;
            cycles.push(write(
                &format!("cycle{index}/{}.csv", span.cycle.name),
                cycle_csv(&span.cycle).as_bytes(),
            )?);
        }
        let stderr = std::fs::File::create(folder.path().join("bridge.log"))
            .map_err(|e| dask(format!("cannot write the bridge's log: {e}")))?;
        let mut child = Command::new(&target.python)
            .args(["-m", BRIDGE_MODULE, &target.address])
            .arg(&target.worker_fmu_tools)
            .current_dir(&target.python_root)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .map_err(|e| {
                dask(format!(
                    "cannot start the bridge `{} -m {BRIDGE_MODULE}` in {}: {e}",
                    target.python.display(),
                    target.python_root.display()
                ))
            })?;
        let (Some(input), Some(output)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            return Err(dask("the bridge has no input or output".into()));
        };
        let runs = Self {
            bridge: Mutex::new(Bridge {
                child,
                input: Some(input),
                output: BufReader::new(output),
            }),
            spans: spans.to_vec(),
            map: sources.map.clone(),
            address: target.address.clone(),
            folder,
        };
        let mut files: Vec<(String, PathBuf)> = vec![
            ("driver".into(), driver),
            ("vehicle".into(), sources.vehicle.clone()),
        ];
        files.extend(
            cycles
                .into_iter()
                .enumerate()
                .map(|(index, path)| (format!("cycle{index}"), path)),
        );
        let line = serde_json::to_string(&Files {
            files: files
                .iter()
                .map(|(k, p)| (k.as_str(), p.as_path()))
                .collect(),
        })
        .map_err(|e| dask(format!("cannot write the files' line: {e}")))?;
        let reply = runs.exchange(&line)?;
        if let Some(error) = reply.error {
            return Err(dask(error));
        }
        if !reply.ready {
            return Err(dask("the bridge did not say it was ready".into()));
        }
        Ok(runs)
    }

    /// The rows of `setup` on every calibration cycle, in the spans' order. A run that failed is its
    /// [`CalibrationError::Experiment`], as a local run's would be; a bridge or cluster that failed is
    /// [`CalibrationError::Dask`].
    pub fn rows(&self, setup: &DriverSetup) -> Result<Vec<TableRow>, CalibrationError> {
        let tasks = self
            .spans
            .iter()
            .enumerate()
            .map(|(index, span)| RunTask {
                driver: "driver".into(),
                vehicle: "vehicle".into(),
                map: self.map.clone(),
                cycle: format!("cycle{index}").into(),
                duration_s: span.duration_s,
                setup_name: setup.name.clone(),
                parameters: setup.parameters.clone(),
            })
            .collect();
        let dask = |message: String| CalibrationError::Dask(format!("{}: {message}", self.address));
        let line = serde_json::to_string(&Request { tasks })
            .map_err(|e| dask(format!("cannot write a request: {e}")))?;
        let reply = self.exchange(&line)?;
        if reply.results.len() != self.spans.len() {
            return Err(dask(reply.error.unwrap_or_else(|| {
                format!(
                    "the bridge answered {} results for {} runs",
                    reply.results.len(),
                    self.spans.len()
                )
            })));
        }
        reply
            .results
            .into_iter()
            .zip(&self.spans)
            .map(|(result, span)| match (result.outcome, result.error) {
                (Some(RunOutcome::Row(row)), _) => Ok(row),
                (Some(RunOutcome::Failed(reason)), _) => Err(CalibrationError::Experiment {
                    experiment: format!("{} on {} (on Dask)", setup.name, span.cycle.name),
                    reason,
                }),
                (None, error) => {
                    Err(dask(error.unwrap_or_else(|| {
                        "a task gave neither a row nor an error".into()
                    })))
                }
            })
            .collect()
    }

    /// Sends one line and reads the bridge's answer.
    fn exchange(&self, line: &str) -> Result<Reply, CalibrationError> {
        let lost = |what: String| {
            CalibrationError::Dask(format!(
                "{}: {what}{}",
                self.address,
                self.bridge_log_tail()
            ))
        };
        let mut bridge = self
            .bridge
            .lock()
            .map_err(|_| lost("the bridge's lock is poisoned".into()))?;
        let Some(input) = bridge.input.as_mut() else {
            return Err(lost("the bridge is closed".into()));
        };
        writeln!(input, "{line}")
            .and_then(|()| input.flush())
            .map_err(|e| lost(format!("the bridge stopped reading ({e})")))?;
        let mut answer = String::new();
        match bridge.output.read_line(&mut answer) {
            Ok(0) => Err(lost("the bridge ended".into())),
            Ok(_) => serde_json::from_str(&answer)
                .map_err(|e| lost(format!("the bridge's answer is not understood ({e})"))),
            Err(e) => Err(lost(format!("cannot read the bridge's answer ({e})"))),
        }
    }

    /// The last lines of the bridge's error stream, for a message (empty when it wrote none).
    fn bridge_log_tail(&self) -> String {
        let mut text = String::new();
        if let Ok(mut file) = std::fs::File::open(self.folder.path().join("bridge.log")) {
            let _ = file.read_to_string(&mut text);
        }
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        if lines.is_empty() {
            String::new()
        } else {
            let tail = &lines[lines.len().saturating_sub(STDERR_TAIL_LINES)..];
            format!("; the bridge said: {}", tail.join(" / "))
        }
    }
}

impl Drop for RemoteRuns {
    /// Ends the bridge's input, so that it closes its client, and stops it if it does not end soon.
    fn drop(&mut self) {
        let Ok(bridge) = self.bridge.get_mut() else {
            return;
        };
        bridge.input = None;
        let started = Instant::now();
        while started.elapsed() < BRIDGE_CLOSE_TIMEOUT {
            if let Ok(Some(_)) = bridge.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = bridge.child.kill();
        let _ = bridge.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cycle_written_for_the_workers_reads_back_to_the_same_numbers_and_name() {
        let cycle = DriveCycle {
            name: "wltc_class3b".into(),
            time_s: vec![0.0, 0.1, 1.0 / 3.0, 7.000_000_000_000_001],
            speed_mps: vec![0.0, 1e-17, 13.888_888_888_888_89, 2.0_f64.sqrt()],
            grade: vec![0.0, -0.015, 0.020_000_000_000_000_004, 0.0],
        };
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("wltc_class3b.csv");
        std::fs::write(&path, cycle_csv(&cycle)).unwrap();
        let back = DriveCycle::read_csv(&path).unwrap();
        assert_eq!(back.name, cycle.name);
        assert_eq!(back.time_s, cycle.time_s);
        assert_eq!(back.speed_mps, cycle.speed_mps);
        assert_eq!(back.grade, cycle.grade);
    }

    #[test]
    fn a_task_and_its_outcome_cross_as_json_unchanged() {
        let task = RunTask {
            driver: "driver".into(),
            vehicle: "vehicle".into(),
            map: InterfaceMap::default(),
            cycle: "cycle0".into(),
            duration_s: Some(600.0),
            setup_name: "pi_ff_human".into(),
            parameters: vec![
                ("controller".into(), ParameterValue::Text("pi_ff".into())),
                ("human_limits".into(), ParameterValue::Boolean(true)),
                ("pi_kp".into(), ParameterValue::Real(0.1 + 0.2)),
                ("pi_ki".into(), ParameterValue::Real(3.0)),
            ],
        };
        let text = serde_json::to_string(&task).unwrap();
        assert_eq!(serde_json::from_str::<RunTask>(&text).unwrap(), task);
        let row = RunOutcome::Row(TableRow {
            cycle: "hwfet".into(),
            controller: "mpc".into(),
            rmsse_kmh: 0.123_456_789_012_345_67,
            iwr_pct: None,
            band_violations: 3,
            reversals_per_km: Some(55.000_000_000_000_01),
            accelerator_pumping: 4,
            wall_time_s: 1.5,
        });
        let text = serde_json::to_string(&row).unwrap();
        assert_eq!(serde_json::from_str::<RunOutcome>(&text).unwrap(), row);
    }
}
