//! What the tests over packaged FMUs share: the workspace and the packaged FMUs.
#![allow(dead_code)] // each test file uses a different part

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Where the packaged FMUs are: `$FMU_DIR`, else `target/fmu` of the workspace.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/fmu"))
}

/// A packaged FMU, by its path in the FMU folder.
///
/// # Panics
/// When it is missing, with the command that makes it: a test must not pass by skipping.
pub fn packaged(name: &str) -> PathBuf {
    let path = fmu_dir().join(name);
    assert!(
        path.exists(),
        "{} is missing: run `cargo run --release -p fmu-tools -- package` first",
        path.display()
    );
    path
}
