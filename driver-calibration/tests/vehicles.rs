//! Calibration (phase 1) of the packaged FMUs: the reference truck reproduces the committed model file of the
//! simplified vehicle, every test vehicle is identified through its interface map, and a vehicle that cannot
//! be identified is refused with its reason. Needs the packaged FMUs (`FMU_DIR`, else `target/fmu`).

use std::path::{Path, PathBuf};

use driver_calibration::driveline::{GearSource, RatioSource};
use driver_calibration::model::ALL_VALIDATION;
use driver_calibration::{calibrate, CalibrateOptions, Calibration, CalibrationError};

mod common;

use common::{packaged, workspace};

fn options(fmu: &str, map: Option<&Path>, command: &str) -> CalibrateOptions {
    CalibrateOptions {
        interface: map.map(Path::to_path_buf),
        command: command.into(),
        ..CalibrateOptions::new(packaged(fmu))
    }
}

fn run(options: &CalibrateOptions) -> Result<Calibration, CalibrationError> {
    calibrate(options, &|_| {})
}

fn validation_fit(calibration: &Calibration) -> f64 {
    calibration
        .fits
        .iter()
        .find(|r| r.data_set == ALL_VALIDATION)
        .and_then(|r| r.fit_percent)
        .expect("a validation fit")
}

fn map_file(text: &str) -> (tempfile::TempDir, PathBuf) {
    let folder = tempfile::tempdir().expect("temporary folder");
    let path = folder.path().join("map.toml");
    std::fs::write(&path, text).expect("map written");
    (folder, path)
}

#[test]
fn the_reference_truck_reproduces_the_committed_simplified_vehicle_model() {
    let map = workspace().join("tools/vehicles/reference_dc09.toml");
    // The command line `fmu-tools calibrate` records for these arguments.
    let command =
        "fmu-tools calibrate Vehicle.fmu --interface reference_dc09.toml --sample-time 0.1";
    let calibration = run(&options("Vehicle.fmu", Some(&map), command)).expect("calibrates");
    let committed_path = workspace().join("fmu-vehicle/resources/calibrated_model.json");
    let committed = std::fs::read_to_string(&committed_path).expect("committed model file");
    assert!(
        committed == calibration.model.to_json().expect("JSON"),
        "{} differs from what `{command}` writes now: regenerate it with `cargo run --release -p fmu-tools -- \
         calibrate target/fmu/Vehicle.fmu --interface tools/vehicles/reference_dc09.toml --out /tmp/dc09` and copy \
         /tmp/dc09/model.json there (the suite's and the golden figures of the simplified scenarios move with it)",
        committed_path.display()
    );
    assert!(
        validation_fit(&calibration) > 93.0,
        "{:?}",
        calibration.fits
    );
    let d = &calibration.driveline;
    assert_eq!(
        (d.gear_source, d.ratio_source),
        (GearSource::GearOutput, RatioSource::EngineSpeed)
    );
    assert_eq!(d.gear_count(), 12);
    assert_eq!(d.driveline.lowest_gear, 2, "the truck pulls away in 2nd");
    // The GRS900's 2nd gear and the 2.64 axle on the 0.492 m tyre, as a total ratio for the 0.5 m tyre.
    let second = d.driveline.gear_ratios[1];
    assert!(
        (second / (9.14 * 2.64 * 0.5 / 0.492) - 1.0).abs() < 0.01,
        "{second}"
    );
    let p = &calibration.figures.parameters;
    assert!((p.ff_full_brake_deceleration - 5.0).abs() < 0.3, "{p:?}");
    assert!(
        (p.ff_rolling_resistance / 0.0055 - 1.0).abs() < 0.2,
        "{p:?}"
    );
}

#[test]
fn every_test_vehicle_is_identified_through_its_interface_map() {
    for (fmu, map, gears) in [
        ("test-vehicles/CityBus.fmu", "citybus.toml", 6),
        ("test-vehicles/ElectricTruck.fmu", "electrictruck.toml", 1),
        ("test-vehicles/DeliveryVan.fmu", "deliveryvan.toml", 6),
    ] {
        let map = workspace().join("tools/vehicles").join(map);
        let calibration =
            run(&options(fmu, Some(&map), "test")).unwrap_or_else(|e| panic!("{fmu}: {e}"));
        assert_eq!(calibration.driveline.gear_count(), gears, "{fmu}");
        let fit = validation_fit(&calibration);
        assert!(fit > 70.0, "{fmu}: validation fit {fit} %");
        calibration.model.validate().expect("a valid model file");
        assert!(calibration.experiments.len() > 10, "{fmu}");
    }
}

#[test]
fn the_van_reads_kmh_and_fraction_pedals_and_its_mass_from_two_parameters() {
    let map = workspace().join("tools/vehicles/deliveryvan.toml");
    let calibration = run(&options(
        "test-vehicles/DeliveryVan.fmu",
        Some(&map),
        "test",
    ))
    .expect("calibrates");
    assert_eq!(calibration.interface.mass.kg, Some(3500.0));
    let top_kmh = calibration.findings.top_speed_mps * 3.6;
    // Driven to the calibration's speed cap (133 km/h), below the van's 168 km/h.
    assert!((125.0..140.0).contains(&top_kmh), "{top_kmh}");
    // 5 % free brake travel and 6.43 m/s² at full brake (docs/test-vehicles.md).
    let brake = &calibration.figures.brake;
    assert!((brake.free_travel_pct - 5.0).abs() < 1.5, "{brake:?}");
    assert!(
        (brake.full_brake_deceleration_mps2 - 6.43 * 0.95).abs() < 0.5,
        "{brake:?}"
    );
}

#[test]
fn without_gear_and_engine_speed_the_electric_truck_is_one_virtual_gear() {
    let (_folder, map) =
        map_file("[engine_speed]\nconnected = false\n[parameters]\nmass = 40000.0\n");
    let calibration = run(&options(
        "test-vehicles/ElectricTruck.fmu",
        Some(&map),
        "test",
    ))
    .expect("calibrates");
    assert_eq!(calibration.driveline.ratio_source, RatioSource::Virtual);
    assert!(calibration.interface.engine_speed.is_none());
    assert!(validation_fit(&calibration) > 70.0);
}

#[test]
fn without_engine_speed_the_bus_ratios_come_from_its_shift_speeds() {
    let (_folder, map) =
        map_file("[engine_speed]\nconnected = false\n[parameters]\nmass = 18000.0\n");
    let calibration =
        run(&options("test-vehicles/CityBus.fmu", Some(&map), "test")).expect("calibrates");
    let d = &calibration.driveline;
    assert_eq!(
        (d.gear_source, d.ratio_source),
        (GearSource::GearOutput, RatioSource::ShiftSpeeds)
    );
    assert_eq!(d.gear_count(), 6);
    assert!(d.driveline.gear_ratios.windows(2).all(|w| w[1] < w[0]));
}

#[test]
fn an_fmu_error_mid_experiment_is_reported_with_its_experiment() {
    let (_folder, map) =
        map_file("[parameters]\nfault_stop_kind = \"error\"\nfault_stop_time = 5.0\n");
    let e = run(&options("Vehicle.fmu", Some(&map), "test")).expect_err("the FMU fails at 5 s");
    assert!(matches!(e, CalibrationError::Experiment { .. }), "{e}");
    assert_eq!(e.exit_code(), 4);
    assert!(e.to_string().contains("probe"), "{e}");
}

#[test]
fn pedals_swapped_in_the_map_give_no_response_to_the_accelerator() {
    // The map's accelerator is the vehicle's brake: full "accelerator" holds the truck.
    let (_folder, map) =
        map_file("[accelerator]\nname = \"brake_pedal\"\n[brake]\nname = \"accelerator_pedal\"\n");
    let e = run(&options("Vehicle.fmu", Some(&map), "test")).expect_err("not identifiable");
    assert_eq!(e.exit_code(), 3, "{e}");
    assert!(
        e.to_string().contains("no response to the accelerator"),
        "{e}"
    );
}

#[test]
fn a_map_naming_a_variable_the_fmu_lacks_is_refused_before_any_experiment() {
    let (_folder, map) = map_file("[speed]\nname = \"vehicle_speed_kmh\"\n");
    let e = run(&options("Vehicle.fmu", Some(&map), "test")).expect_err("refused");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("`vehicle_speed_kmh`"), "{e}");
}
