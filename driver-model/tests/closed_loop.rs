//! Closed loop on two plants, the point-mass test truck and the reference truck of `vehicle-model` (40 t, 9 L):
//! both controllers settle on a constant desired speed, the human limits hold on the thesis's step test, and a
//! gearbox stuck in neutral is handled.

mod common;

use common::{reference_truck, run, staircase, Plant, Record, Truck};
use driver_model::{pi_ff::PiFfSettings, ControllerKind, DriverSettings};

/// Both plants, fresh, with an optional neutral fault window [s].
fn plants(neutral_fault_s: Option<(f64, f64)>) -> [(Box<dyn Plant>, &'static str); 2] {
    let mut truck = Truck::at_rest();
    truck.neutral_fault_s = neutral_fault_s;
    [
        (Box::new(truck), "test truck"),
        (
            Box::new(reference_truck(neutral_fault_s)),
            "reference truck",
        ),
    ]
}

const KMH_PER_MPS: f64 = 3.6;

fn pid() -> DriverSettings {
    DriverSettings::default()
}

fn pi_ff(human_limits: bool) -> DriverSettings {
    DriverSettings {
        controller: ControllerKind::PiFeedForward,
        pi_ff: PiFfSettings {
            human_limits,
            ..PiFfSettings::DEFAULT
        },
        ..Default::default()
    }
}

/// Largest |speed - desired| [km/h] over the records from `from_s` on.
fn largest_error_kmh(records: &[Record], from_s: f64) -> f64 {
    records
        .iter()
        .filter(|r| r.time_s >= from_s)
        .map(|r| (r.speed_mps - r.desired_mps).abs() * KMH_PER_MPS)
        .fold(0.0, f64::max)
}

/// The first time after which the error stays within `band_kmh`.
fn settling_time_s(records: &[Record], band_kmh: f64) -> f64 {
    records
        .iter()
        .rev()
        .find(|r| (r.speed_mps - r.desired_mps).abs() * KMH_PER_MPS > band_kmh)
        .map_or(0.0, |r| r.time_s)
}

fn settles_on_constant_desired_speed(settings: DriverSettings, name: &str) {
    let desired_mps = 20.0;
    for (mut plant, plant_name) in plants(None) {
        let records = run(settings.clone(), plant.as_mut(), &|_| desired_mps, 150.0);
        let settled_s = settling_time_s(&records, 0.3);
        let overshoot_kmh = records
            .iter()
            .map(|r| (r.speed_mps - desired_mps) * KMH_PER_MPS)
            .fold(0.0, f64::max);
        println!("{name} on the {plant_name}: within 0.3 km/h from {settled_s:.1} s, overshoot {overshoot_kmh:.2} km/h");
        let error_kmh = largest_error_kmh(&records, 100.0);
        assert!(
            error_kmh < 0.3,
            "{name} on the {plant_name}: error {error_kmh:.3} km/h after 100 s"
        );
    }
}

#[test]
fn pid_settles_within_0_3_kmh_of_a_constant_desired_speed() {
    settles_on_constant_desired_speed(pid(), "pid");
}

#[test]
fn pi_ff_settles_within_0_3_kmh_of_a_constant_desired_speed() {
    settles_on_constant_desired_speed(pi_ff(false), "pi_ff");
}

#[test]
fn pi_ff_with_human_limits_settles_within_0_3_kmh_of_a_constant_desired_speed() {
    settles_on_constant_desired_speed(pi_ff(true), "pi_ff human");
}

/// Step-test figures, printed for tuning and the report.
fn staircase_report(settings: DriverSettings, plant: &mut dyn Plant, name: &str) -> Vec<Record> {
    let records = run(settings, plant, &staircase, 355.0);
    let rms_kmh = (records
        .iter()
        .map(|r| ((r.speed_mps - r.desired_mps) * KMH_PER_MPS).powi(2))
        .sum::<f64>()
        / records.len() as f64)
        .sqrt();
    print!("{name}: rms {rms_kmh:.2} km/h;");
    let mut previous_level = 0.0;
    for step in 0..7 {
        // From the step to 3 s before the next: the preview makes the driver act ahead of the next step.
        let from_s = 5.0 + 50.0 * step as f64;
        let window: Vec<Record> = records
            .iter()
            .filter(|r| r.time_s >= from_s && r.time_s < from_s + 47.0)
            .copied()
            .collect();
        let target = window[0].desired_mps;
        let up = target > previous_level;
        previous_level = target;
        let overshoot = window
            .iter()
            .map(|r| if up { r.speed_mps - target } else { target - r.speed_mps } * KMH_PER_MPS)
            .fold(0.0, f64::max);
        let settle = window
            .iter()
            .rev()
            .find(|r| (r.speed_mps - target).abs() * KMH_PER_MPS > 0.3)
            .map_or(0.0, |r| r.time_s - from_s);
        print!(" [{target:.0} m/s: os {overshoot:.2} km/h, settle {settle:.1} s]");
    }
    println!();
    records
}

#[test]
fn human_limits_hold_on_the_step_test_for_every_controller() {
    for (settings, name) in [
        (pid(), "pid"),
        (pi_ff(true), "pi_ff human"),
        (pi_ff(false), "pi_ff"),
    ] {
        for (mut plant, plant_name) in plants(None) {
            let name = format!("{name} on the {plant_name}");
            let records = staircase_report(settings.clone(), plant.as_mut(), &name);
            check_human_limits(&settings, &records, &name);
        }
    }
}

/// One pedal at a time always; with the human limits also the press and release rates and the foot transfer.
fn check_human_limits(settings: &DriverSettings, records: &[Record], name: &str) {
    let ts = settings.common.sample_time_s;
    let press_step = settings.common.pedal_press_rate_pct_per_s * ts;
    let release_step = settings.common.pedal_release_rate_pct_per_s * ts;
    let transfer_s = settings.common.foot_transfer_time_s;
    let mut last_release: Option<(f64, bool)> = None; // (time, was the accelerator)
    for pair in records.windows(2) {
        let (before, now) = (pair[0].out, pair[1].out);
        assert!(
            now.accelerator_pedal_pct == 0.0 || now.brake_pedal_pct == 0.0,
            "{name}: both pedals"
        );
        if !settings.applies_human_limits() {
            continue;
        }
        for (b, n) in [
            (before.accelerator_pedal_pct, now.accelerator_pedal_pct),
            (before.brake_pedal_pct, now.brake_pedal_pct),
        ] {
            assert!(n - b <= press_step + 1e-9, "{name}: press rate");
            assert!(b - n <= release_step + 1e-9, "{name}: release rate");
        }
        if before.accelerator_pedal_pct > 0.0 && now.accelerator_pedal_pct == 0.0 {
            last_release = Some((pair[1].time_s, true));
        }
        if before.brake_pedal_pct > 0.0 && now.brake_pedal_pct == 0.0 {
            last_release = Some((pair[1].time_s, false));
        }
        let pressed_gas = before.accelerator_pedal_pct == 0.0 && now.accelerator_pedal_pct > 0.0;
        let pressed_brake = before.brake_pedal_pct == 0.0 && now.brake_pedal_pct > 0.0;
        if let Some((released_s, was_gas)) = last_release {
            if (pressed_gas && !was_gas) || (pressed_brake && was_gas) {
                let gap_s = pair[1].time_s - released_s;
                assert!(
                    gap_s >= transfer_s - 1e-9,
                    "{name}: foot transfer {gap_s} s"
                );
            }
        }
    }
}

#[test]
fn neutral_fault_is_released_and_recovered_with_little_overshoot() {
    for (settings, name) in [
        (pid(), "pid"),
        (pi_ff(true), "pi_ff human"),
        (pi_ff(false), "pi_ff"),
    ] {
        for (mut plant, plant_name) in plants(Some((80.0, 86.0))) {
            let records = run(settings.clone(), plant.as_mut(), &|_| 15.0, 130.0);
            let overshoot_kmh = records
                .iter()
                .filter(|r| r.time_s > 86.0)
                .map(|r| (r.speed_mps - 15.0) * KMH_PER_MPS)
                .fold(0.0, f64::max);
            println!("{name} on the {plant_name}: overshoot after the neutral fault {overshoot_kmh:.2} km/h");
            assert!(
                overshoot_kmh < 2.0,
                "{name} on the {plant_name}: overshoot {overshoot_kmh} km/h after the fault"
            );
            // Stuck from 80 s: the gas stays pressed (too slow, and it may be a normal shift) until the stuck time
            // (2 s, perceived 0.16 s late by the human drivers), then it is released and stays off for the retry
            // wait (1 s) before the driver tries again.
            let in_fault: Vec<&Record> = records
                .iter()
                .filter(|r| r.time_s > 80.1 && r.time_s < 86.0)
                .collect();
            assert!(
                in_fault.iter().all(|r| r.gear == 0),
                "{plant_name}: the fault is not a neutral"
            );
            let released = in_fault
                .iter()
                .position(|r| r.out.accelerator_pedal_pct == 0.0);
            let released =
                released.unwrap_or_else(|| panic!("{name}: gas never released in neutral"));
            let released_s = in_fault[released].time_s;
            assert!(
                (82.0 - 1e-9..82.16 + 0.6).contains(&released_s),
                "{name} on the {plant_name}: released at {released_s} s"
            );
            let off = in_fault[released..]
                .iter()
                .take_while(|r| r.out.accelerator_pedal_pct == 0.0)
                .count();
            assert!(
                off as f64 * 0.02 >= 1.0 - 1e-9,
                "{name} on the {plant_name}: off the gas only {off} samples"
            );
        }
    }
}
