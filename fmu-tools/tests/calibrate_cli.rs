//! `fmu-tools calibrate`: the output folder on success; on failure the reason, the exit code and nothing
//! written.

mod cosim_support;

use std::path::Path;
use std::process::{Command, Output};

use cosim_support::{fmu_dir, packaged, repo_root};

fn calibrate(args: &[&str]) -> Output {
    packaged("Vehicle");
    Command::new(env!("CARGO_BIN_EXE_fmu-tools"))
        .arg("calibrate")
        .args(args)
        .arg("--quiet")
        .current_dir(repo_root())
        .output()
        .expect("run fmu-tools")
}

fn text(output: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

fn path(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

#[test]
fn the_van_calibrates_into_a_folder_with_the_model_the_report_and_the_figures() {
    let root = tempfile::tempdir().expect("temporary folder");
    let out = root.path().join("van");
    let fmu = fmu_dir().join("test-vehicles/DeliveryVan.fmu");
    let output = calibrate(&[
        path(&fmu),
        "--interface",
        "tools/vehicles/deliveryvan.toml",
        "--out",
        path(&out),
        // (The calibrated driver and its comparison are tests/calibrated_driver.rs's.)
        "--no-driver",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    assert!(!out.join("Driver.fmu").exists(), "--no-driver wrote one");
    for file in [
        "model.json",
        "identification.md",
        "interface.json",
        "pi_ff.json",
        "plots/full_load.png",
    ] {
        assert!(
            out.join(file).is_file(),
            "{file} missing: {}",
            text(&output)
        );
    }
    vehicle_ident::IdentifiedModel::load(&out.join("model.json"))
        .expect("a model file the MPC reads");
    let interface = std::fs::read_to_string(out.join("interface.json")).expect("interface.json");
    assert!(
        interface.contains("\"variable\": \"vehicle_speed_kmh\""),
        "{interface}"
    );
    let pi_ff = std::fs::read_to_string(out.join("pi_ff.json")).expect("pi_ff.json");
    assert!(pi_ff.contains("\"ff_full_brake_deceleration\""), "{pi_ff}");
    assert!(String::from_utf8_lossy(&output.stdout).contains("all validation experiments"));
    // Only the folder itself: the partial folder was renamed into place.
    assert_eq!(std::fs::read_dir(root.path()).expect("listing").count(), 1);
}

#[test]
fn a_refused_map_exits_2_and_writes_nothing() {
    let root = tempfile::tempdir().expect("temporary folder");
    let map = root.path().join("map.toml");
    std::fs::write(&map, "[speed]\nname = \"velocity\"\n").expect("map");
    let out = root.path().join("out");
    let output = calibrate(&[
        path(&fmu_dir().join("Vehicle.fmu")),
        "--interface",
        path(&map),
        "--out",
        path(&out),
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("`velocity`") && stderr.contains("nothing was written"),
        "{stderr}"
    );
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(root.path()).expect("listing").count(),
        1,
        "only the map"
    );
}

#[test]
fn an_fmu_error_in_an_experiment_exits_4_and_writes_nothing() {
    let root = tempfile::tempdir().expect("temporary folder");
    let map = root.path().join("map.toml");
    std::fs::write(
        &map,
        "[parameters]\nfault_stop_kind = \"error\"\nfault_stop_time = 30.0\n",
    )
    .expect("map");
    let out = root.path().join("out");
    let output = calibrate(&[
        path(&fmu_dir().join("Vehicle.fmu")),
        "--interface",
        path(&map),
        "--out",
        path(&out),
    ]);
    assert_eq!(output.status.code(), Some(4), "{}", text(&output));
    assert!(
        String::from_utf8_lossy(&output.stderr).contains("failed at t = 30"),
        "{}",
        text(&output)
    );
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(root.path()).expect("listing").count(), 1);
}

#[test]
fn a_vehicle_that_does_not_respond_exits_3_and_leaves_an_earlier_output_alone() {
    let root = tempfile::tempdir().expect("temporary folder");
    let out = root.path().join("out");
    std::fs::create_dir_all(&out).expect("folder");
    std::fs::write(out.join("interface.json"), "{}").expect("an earlier calibration's marker");
    let map = root.path().join("map.toml");
    std::fs::write(
        &map,
        "[accelerator]\nname = \"brake_pedal\"\n[brake]\nname = \"accelerator_pedal\"\n",
    )
    .expect("map");
    let output = calibrate(&[
        path(&fmu_dir().join("Vehicle.fmu")),
        "--interface",
        path(&map),
        "--out",
        path(&out),
    ]);
    assert_eq!(output.status.code(), Some(3), "{}", text(&output));
    assert_eq!(
        std::fs::read_to_string(out.join("interface.json")).expect("kept"),
        "{}"
    );
}
