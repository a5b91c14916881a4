//! Shared helpers of the `cosim_*` tests: the packaged FMUs, the C fixture as a loaded FMU, configs.
#![allow(dead_code)] // each test file uses a different part

use std::path::{Path, PathBuf};

use fmi_host::cosim::{
    Connection, CosimConfig, MasterOptions, ParameterValue, ParticipantConfig, SourceConfig,
};
use fmi_host::fmu::{Fmu, FmuArchive};
use fmu_tools::scenario::ScenarioContext;

#[path = "../common/mod.rs"]
mod common;

/// The workspace root (tools/..).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ has a parent")
        .to_path_buf()
}

/// Where the packaged FMUs are: `$FMU_DIR`, else `<repo>/target/fmu`.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join("target").join("fmu"))
}

/// The packaged `<name>.fmu`; fails (not skips) with the command that packages it when it is missing.
pub fn packaged(name: &str) -> PathBuf {
    let path = fmu_dir().join(format!("{name}.fmu"));
    assert!(
        path.is_file(),
        "{} is missing: run `cargo run --release -p fmu-tools -- package --out target/fmu` first \
         (or point FMU_DIR at the folder holding {name}.fmu)",
        path.display()
    );
    path
}

/// The packaged FMU, loaded.
pub fn load_packaged(name: &str) -> Fmu {
    FmuArchive::open(packaged(name))
        .expect("open the packaged FMU")
        .load()
        .expect("load the packaged FMU")
}

/// The scenario context of the repository, with the packaged FMUs.
pub fn context() -> ScenarioContext {
    ScenarioContext {
        repo_root: repo_root(),
        fmu_dir: fmu_dir(),
    }
}

/// A suite scenario of `tools/scenarios` (`name` without `.toml`) run with `controller` as the suite runs it,
/// with its drive-quality metrics (an error when they cannot be computed).
pub fn run_scenario(
    name: &str,
    controller: &str,
) -> (
    fmi_host::cosim::RunResult,
    Result<drive_metrics::metrics::Metrics, String>,
) {
    use fmu_tools::scenario::{FmuCache, RunOverrides, Scenario};
    let path = repo_root().join(format!("tools/scenarios/{name}.toml"));
    let scenario = Scenario::from_file(&path).expect("scenario");
    let context = ScenarioContext::discover(Some(fmu_dir()));
    let prepared = scenario
        .prepare(
            &context,
            &FmuCache::default(),
            Some(controller),
            &RunOverrides::default(),
        )
        .expect("prepare");
    let settings = fmu_tools::suite::metric_settings(&prepared.vehicle_parameters);
    let (roles, metrics_from_s) = (prepared.roles.clone(), prepared.metrics_from_s);
    let result = prepared.cosimulation.run().expect("the run starts");
    let (_, metrics) =
        fmu_tools::suite::run_metrics(&result.recording, &roles, &settings, metrics_from_s);
    (result, metrics)
}

/// The C fixture (dx/dt = -k x + u, see tests/fixtures/test_dahlquist), compiled, packaged and loaded; the
/// folder holds the .fmu and must outlive the FMU's use.
pub struct Fixture {
    pub dir: tempfile::TempDir,
    pub path: PathBuf,
    pub fmu: Fmu,
}

pub fn fixture() -> Fixture {
    let dir = tempfile::tempdir().expect("temporary folder");
    let path = common::fixture_fmu(dir.path(), common::Variant::Good);
    let fmu = FmuArchive::open(&path)
        .expect("open the fixture")
        .load()
        .expect("load the fixture");
    Fixture { dir, path, fmu }
}

/// A participant with parameters given as `(name, value)`.
pub fn participant(
    name: &str,
    fmu: &Fmu,
    step_s: f64,
    parameters: &[(&str, ParameterValue)],
) -> ParticipantConfig {
    ParticipantConfig {
        name: name.to_string(),
        fmu: fmu.clone(),
        step_s,
        parameters: parameters
            .iter()
            .map(|(n, v)| (n.to_string(), v.clone()))
            .collect(),
    }
}

/// A configuration from its parts.
pub fn config(
    participants: Vec<ParticipantConfig>,
    connections: &[&str],
    sources: Vec<SourceConfig>,
    stop_time_s: f64,
) -> CosimConfig {
    CosimConfig {
        participants,
        connections: connections
            .iter()
            .map(|c| c.parse::<Connection>().expect("test connection"))
            .collect(),
        sources,
        options: MasterOptions {
            stop_time_s,
            ..MasterOptions::default()
        },
    }
}
