//! The packager's archive layout, its determinism and its documentation, and `info`, on the C fixture.

mod common;

use std::io::Read;
use std::process::Command;

use common::{fixture_fmu, Variant};

fn entries(path: &std::path::Path) -> Vec<String> {
    let zip =
        zip::ZipArchive::new(std::fs::File::open(path).expect("test setup")).expect("test setup");
    zip.file_names()
        .map(|n| n.expect("test setup").into_owned())
        .collect()
}

fn entry_text(path: &std::path::Path, name: &str) -> String {
    let mut zip =
        zip::ZipArchive::new(std::fs::File::open(path).expect("test setup")).expect("test setup");
    let mut text = String::new();
    zip.by_name(name)
        .expect("test setup")
        .read_to_string(&mut text)
        .expect("test setup");
    text
}

#[test]
fn archive_has_the_standard_layout_in_sorted_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture_fmu(dir.path(), Variant::Good);
    assert_eq!(
        entries(&path),
        [
            "binaries/linux64/TestDahlquist.so",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/greeting.txt",
        ]
    );
    assert_eq!(
        entry_text(&path, "modelDescription.xml"),
        std::fs::read_to_string(common::fixture_xml()).unwrap()
    );
}

#[test]
fn packaging_twice_gives_the_same_bytes() {
    let first = tempfile::tempdir().unwrap();
    let second = tempfile::tempdir().unwrap();
    let a = std::fs::read(fixture_fmu(first.path(), Variant::Good)).unwrap();
    // A different modification time of the inputs must not show in the archive.
    std::thread::sleep(std::time::Duration::from_millis(1100));
    let b = std::fs::read(fixture_fmu(second.path(), Variant::Good)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn documentation_lists_variables_units_and_enumerations() {
    let dir = tempfile::tempdir().unwrap();
    let html = entry_text(
        &fixture_fmu(dir.path(), Variant::Good),
        "documentation/index.html",
    );
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("<h1>TestDahlquist</h1>"));
    assert!(html.contains(
        "<tr><td>k</td><td>parameter</td><td>fixed</td><td>Real</td><td>1</td><td>1/s</td>\
         <td>0</td><td>100</td><td>Rate constant</td></tr>"
    ));
    assert!(html.contains(
        "<td>mode</td><td>parameter</td><td>fixed</td><td>Enumeration (Mode)</td><td>1</td>"
    ));
    assert!(
        html.contains("<td>x &gt; 0</td>"),
        "descriptions are escaped"
    );
    assert!(html.contains("<h3>Mode</h3>"));
    assert!(html.contains("<tr><td>2</td><td>grow</td><td>dx/dt = k*x + u</td></tr>"));
}

#[test]
fn packaged_fixture_loads_and_steps() {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture_fmu(dir.path(), Variant::Good);
    let fmu = fmi_host::fmu::FmuArchive::open(&path)
        .unwrap()
        .load()
        .unwrap();
    let mut instance = fmu.instantiate("packaged", false, false).unwrap();
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    instance.do_step(0.0, 0.1, true).unwrap();
    assert!((instance.get_real_by_name("x").unwrap() - 0.9).abs() < 1e-12);
}

#[test]
fn info_prints_model_capabilities_experiment_and_variables() {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture_fmu(dir.path(), Variant::Good);
    let output = Command::new(env!("CARGO_BIN_EXE_fmu-tools"))
        .arg("info")
        .arg(&path)
        .output()
        .unwrap();
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    for expected in [
        "FMI Version                              2.0",
        "Model Name                               TestDahlquist",
        "GUID                                     {8c4e810f-3df3-4a00-8276-176fa3c9f000}",
        "Platforms                                linux64",
        "canHandleVariableCommunicationStepSize   true",
        "canGetAndSetFMUstate                     false",
        "Stop Time [s]                            2",
        "Step Size [s]                            0.1",
        "Mode: 1 = decay, 2 = grow",
    ] {
        assert!(text.contains(expected), "missing {expected:?} in\n{text}");
    }
    let k_line = text
        .lines()
        .find(|l| l.trim_start().starts_with("k "))
        .unwrap();
    let cells: Vec<&str> = k_line.split_whitespace().collect();
    assert_eq!(
        cells,
        [
            "k",
            "parameter",
            "fixed",
            "Real",
            "1",
            "1/s",
            "0",
            "100",
            "Rate",
            "constant"
        ]
    );
}

#[test]
fn other_platforms_libraries_go_to_their_own_folders_next_to_this_machines() {
    use fmu_tools::package::{write_fmu, FmuInputs};
    use fmu_tools::platforms::Platform;

    let dir = tempfile::tempdir().unwrap();
    let library = dir.path().join("linux.so");
    std::fs::write(&library, common::fixture_library(Variant::Good)).unwrap();
    let dll = dir.path().join("windows.dll");
    std::fs::write(&dll, b"MZ stand-in").unwrap();
    let output = dir.path().join("Both.fmu");
    write_fmu(
        &FmuInputs {
            model_description: common::fixture_xml(),
            binary: library,
            other_binaries: vec![(Platform::Win64, dll)],
            resources: None,
            extra_resources: Vec::new(),
        },
        &output,
    )
    .unwrap();
    assert_eq!(
        entries(&output),
        [
            "binaries/linux64/TestDahlquist.so",
            "binaries/win64/TestDahlquist.dll",
            "documentation/index.html",
            "modelDescription.xml",
        ]
    );
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&output).unwrap()).unwrap();
    let mut bytes = Vec::new();
    zip.by_name("binaries/win64/TestDahlquist.dll")
        .unwrap()
        .read_to_end(&mut bytes)
        .unwrap();
    assert_eq!(bytes, b"MZ stand-in");
}
