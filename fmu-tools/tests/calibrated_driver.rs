//! The calibrated `Driver.fmu` that `fmu-tools calibrate` writes: its binary takes `resources/calibration.json`
//! as its defaults, its model description's start values say the same (read back through the C API, the three
//! agree), the MPC predicts with the identified model, and the description belongs to that one file: a copy
//! whose file was changed afterwards, or that is instantiated without its resources, is refused.

mod cosim_support;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use cosim_support::{fmu_dir, packaged, repo_root};
use fmi_host::fmu::FmuArchive;
use fmi_host::model_description::VariableKind;

/// Calibrates the van (other names, km/h, 0-1 pedals) into `out`, with a short tuning, and gives the
/// calibrated driver's path.
fn calibrated_van(out: &Path) -> PathBuf {
    calibrated_van_with(out, &["--tune-seconds", "15", "--tune-iterations", "1"])
}

fn calibrated_van_with(out: &Path, tuning: &[&str]) -> PathBuf {
    packaged("Vehicle");
    let driver = packaged("Driver");
    let output = Command::new(env!("CARGO_BIN_EXE_fmu-tools"))
        .arg("calibrate")
        .arg(fmu_dir().join("test-vehicles/DeliveryVan.fmu"))
        .args(["--interface", "tools/vehicles/deliveryvan.toml", "--quiet"])
        // One short held-out span: the comparison's figures are judged in docs/calibration.md, here only that
        // it runs both drivers and reports them.
        .args([
            "--holdout",
            "tools/cycles/udds.csv",
            "--holdout-seconds",
            "40",
        ])
        // (The search itself is driver-calibration's tests/tuning.rs's.)
        .args(tuning)
        .arg("--driver")
        .arg(&driver)
        .arg("--out")
        .arg(out)
        .current_dir(repo_root())
        .output()
        .expect("run fmu-tools");
    assert!(
        output.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    out.join("Driver.fmu")
}

/// The entries of an FMU, by name.
fn entries(path: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(path).expect("open the FMU");
    let mut archive = zip::ZipArchive::new(file).expect("a zip");
    (0..archive.len())
        .map(|i| {
            let mut entry = archive.by_index(i).expect("entry");
            let name = entry.name().expect("name").to_string();
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes).expect("read");
            (name, bytes)
        })
        .collect()
}

fn write_fmu(path: &Path, entries: &[(String, Vec<u8>)]) {
    let mut writer = zip::ZipWriter::new(std::fs::File::create(path).expect("create"));
    for (name, bytes) in entries {
        writer
            .start_file(name, zip::write::SimpleFileOptions::default())
            .expect("entry");
        writer.write_all(bytes).expect("write");
    }
    writer.finish().expect("finish");
}

#[test]
fn the_calibrated_driver_starts_at_the_calibration_and_says_so_in_its_description() {
    let root = tempfile::tempdir().expect("temporary folder");
    let copy = calibrated_van(&root.path().join("van"));
    let shipped = FmuArchive::open(packaged("Driver")).expect("shipped driver");
    let archive = FmuArchive::open(&copy).expect("the copy is an FMU");
    let calibration: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(archive.resources_directory().join("calibration.json"))
            .expect("resources/calibration.json"),
    )
    .expect("JSON");
    let description = archive.model_description().clone();
    assert_ne!(description.guid, shipped.model_description().guid);
    let starts = calibration["start_values"]
        .as_object()
        .expect("start_values");
    assert!(
        starts.contains_key("ff_mass") && starts.len() >= 12,
        "{starts:?}"
    );

    let fmu = archive.load().expect("loads");
    let mut driver = fmu
        .instantiate("calibrated", false, false)
        .expect("the binary accepts the copy's GUID");
    // (FMI 2.0 reads values from initialization mode on.)
    driver.setup_experiment(None, 0.0, None).expect("setup");
    driver.enter_initialization_mode().expect("enter");
    let mut differs_from_shipped = 0;
    for (name, value) in starts {
        let variable = description
            .variable(name)
            .expect("a variable of the driver");
        let shipped_start = shipped
            .model_description()
            .variable(name)
            .and_then(|v| v.start_text());
        let start = variable.start_text().expect("a start value");
        match &variable.kind {
            VariableKind::Real(_) => {
                let read = driver.get_real_by_name(name).expect("read");
                let want = value.as_f64().expect("a number");
                assert_eq!(read, want, "{name}: the binary's value");
                assert_eq!(
                    start.parse::<f64>().expect("a number"),
                    want,
                    "{name}: the XML's start"
                );
            }
            VariableKind::Boolean(_) => {
                let read = driver.get_boolean_by_name(name).expect("read");
                assert_eq!(Some(read), value.as_bool(), "{name}: the binary's value");
                assert_eq!(start, read.to_string(), "{name}: the XML's start");
            }
            other => panic!("{name}: a calibration sets no {other:?}"),
        }
        differs_from_shipped += usize::from(shipped_start.as_deref() != Some(start.as_str()));
    }
    // fmi2Reset starts the instance again at the calibration, not at the binary's own defaults.
    driver
        .set_real_by_name("ff_mass", 20_000.0)
        .expect("a master's value");
    driver.reset().expect("reset");
    driver.setup_experiment(None, 0.0, None).expect("setup");
    driver.enter_initialization_mode().expect("enter");
    let mass = starts["ff_mass"].as_f64().expect("a number");
    assert_eq!(driver.get_real_by_name("ff_mass").expect("read"), mass);
    // The van is not the reference truck: most figures move.
    assert!(
        differs_from_shipped >= 8,
        "only {differs_from_shipped} start values changed"
    );

    // The MPC initializes on the identified model (the copy ships no other) and drives a few samples.
    let mpc = description
        .variable("controller")
        .and_then(|v| description.enumeration_items(v))
        .and_then(|items| items.iter().find(|i| i.name == "mpc"))
        .map(|i| i.value)
        .expect("the mpc item");
    driver.set_integer_by_name("controller", mpc).expect("mpc");
    driver
        .exit_initialization_mode()
        .expect("the MPC has its model");
    driver
        .set_real_by_name("desired_speed", 5.0)
        .expect("desired speed");
    for k in 0..20 {
        driver
            .do_step(f64::from(k) * 0.1, 0.1, true)
            .expect("a sample");
    }
    assert!(driver.get_real_by_name("accelerator_pedal").expect("gas") > 0.0);
}

#[test]
fn a_copy_whose_calibration_was_changed_afterwards_is_refused_by_name() {
    let root = tempfile::tempdir().expect("temporary folder");
    let copy = calibrated_van_with(&root.path().join("van"), &["--no-tuning"]);
    let mut files = entries(&copy);
    let calibration = files
        .iter_mut()
        .find(|(name, _)| name == "resources/calibration.json")
        .expect("the calibration");
    let text = String::from_utf8(calibration.1.clone()).expect("text");
    calibration.1 = text
        .replacen("\"ff_mass\": ", "\"ff_mass\": 1", 1)
        .into_bytes();
    let tampered = root.path().join("Tampered.fmu");
    write_fmu(&tampered, &files);
    let fmu = FmuArchive::open(&tampered)
        .and_then(FmuArchive::load)
        .expect("still an FMU");
    let Err(error) = fmu.instantiate("tampered", false, false) else {
        panic!("the tampered copy was instantiated");
    };
    let message = error.to_string();
    assert!(
        message.contains("another build or another copy of Driver"),
        "{message}"
    );
}

#[test]
fn a_cycle_both_held_out_and_tuned_on_is_refused_before_anything_runs() {
    let root = tempfile::tempdir().expect("temporary folder");
    let out = root.path().join("van");
    let output = Command::new(env!("CARGO_BIN_EXE_fmu-tools"))
        .arg("calibrate")
        .arg(fmu_dir().join("test-vehicles/DeliveryVan.fmu"))
        .args(["--interface", "tools/vehicles/deliveryvan.toml", "--quiet"])
        .args(["--holdout", "tools/cycles/udds.csv"])
        .args(["--tune-cycle", "tools/cycles/udds.csv"])
        .arg("--out")
        .arg(&out)
        .current_dir(repo_root())
        .output()
        .expect("run fmu-tools");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("udds is both a held-out cycle and a calibration cycle"),
        "{stderr}"
    );
    assert!(!out.exists(), "something was written");
}
