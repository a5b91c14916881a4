//! Builds the C test fixture (`tests/fixtures/test_dahlquist`) into `.fmu` files.
#![allow(dead_code)] // each test file uses a different part

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use fmu_tools::package::{write_fmu, FmuInputs};

/// How to compile the fixture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// As its modelDescription.xml says.
    Good,
    /// Accepts another GUID than the one in its modelDescription.xml.
    WrongGuid,
    /// Lacks fmi2CancelStep.
    NoCancelStep,
}

pub fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/test_dahlquist")
}

pub fn fixture_xml() -> PathBuf {
    fixture_dir().join("modelDescription.xml")
}

/// The fixture's shared library, compiled once per variant and test process with the system C compiler.
pub fn fixture_library(variant: Variant) -> &'static [u8] {
    static GOOD: OnceLock<Vec<u8>> = OnceLock::new();
    static WRONG_GUID: OnceLock<Vec<u8>> = OnceLock::new();
    static NO_CANCEL_STEP: OnceLock<Vec<u8>> = OnceLock::new();
    let (cell, define) = match variant {
        Variant::Good => (&GOOD, None),
        Variant::WrongGuid => (
            &WRONG_GUID,
            Some("-DFIXTURE_GUID=\"{00000000-0000-0000-0000-000000000000}\""),
        ),
        Variant::NoCancelStep => (&NO_CANCEL_STEP, Some("-DFIXTURE_OMIT_CANCEL_STEP")),
    };
    cell.get_or_init(|| compile(define))
}

fn compile(define: Option<&str>) -> Vec<u8> {
    let build = tempfile::tempdir().expect("temporary build folder");
    let output = build.path().join("TestDahlquist.so");
    let compiler = std::env::var_os("CC").unwrap_or_else(|| "cc".into());
    let headers = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fmi2-headers");
    let mut command = Command::new(&compiler);
    command
        .args(["-shared", "-fPIC", "-std=c99", "-O1", "-Wall", "-Wextra"])
        .arg("-I")
        .arg(&headers)
        .arg(fixture_dir().join("test_dahlquist.c"))
        .arg("-o")
        .arg(&output);
    if let Some(define) = define {
        command.arg(define);
    }
    let result = command.output().expect("run the C compiler");
    assert!(
        result.status.success(),
        "compiling the fixture failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    std::fs::read(&output).expect("read the compiled fixture")
}

/// Writes the fixture as `<dir>/TestDahlquist.fmu` with the packager and returns its path.
pub fn fixture_fmu(dir: &Path, variant: Variant) -> PathBuf {
    let library = dir.join(format!("fixture-{variant:?}.so"));
    std::fs::write(&library, fixture_library(variant)).expect("write the fixture library");
    let output = dir.join("TestDahlquist.fmu");
    write_fmu(
        &FmuInputs {
            model_description: fixture_xml(),
            binary: library.clone(),
            other_binaries: Vec::new(),
            resources: Some(fixture_dir().join("resources")),
            extra_resources: Vec::new(),
        },
        &output,
    )
    .expect("package the fixture");
    std::fs::remove_file(&library).expect("remove the loose library");
    output
}

/// Names of the entries of a folder, sorted (to check nothing was left behind).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("list folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}
