//! At a steady desired speed on a flat road no driver touches the brake (issue 12): the road load slows the
//! truck whenever it is too fast, so a person lifts off the gas and coasts; the service brake is for slowing
//! down, not for holding a cruise.

mod common;

use common::{reference_truck, run_driver, shipped_model, Plant, Record, Truck};
use driver_model::{pi_ff::PiFfSettings, ControllerKind, Driver, DriverSettings};

/// Motorway cruise [m/s] (85 km/h, a truck's limited speed).
const CRUISE_MPS: f64 = 85.0 / 3.6;
/// Gentle ramp up to the cruise [m/s²].
const RAMP_MPS2: f64 = 0.4;
/// Steady cruise after the ramp [s].
const CRUISE_S: f64 = 300.0;
/// A press counts as a brake application above this [%] (the suite's metric's default).
const APPLICATION_PCT: f64 = 1.0;

fn desired_mps(t_s: f64) -> f64 {
    (RAMP_MPS2 * t_s).min(CRUISE_MPS)
}

fn ramp_end_s() -> f64 {
    CRUISE_MPS / RAMP_MPS2
}

/// The controllers a user drives with (the thesis's internal driver without human limits is a reference only).
fn drivers() -> Vec<(Driver, &'static str)> {
    let pid = DriverSettings::default();
    let pi_ff_human = DriverSettings {
        controller: ControllerKind::PiFeedForward,
        pi_ff: PiFfSettings {
            human_limits: true,
            ..PiFfSettings::DEFAULT
        },
        ..Default::default()
    };
    let mpc = DriverSettings {
        controller: ControllerKind::Mpc,
        ..Default::default()
    };
    vec![
        (Driver::new(pid).expect("valid settings"), "pid"),
        (
            Driver::new(pi_ff_human).expect("valid settings"),
            "pi_ff_human",
        ),
        (
            Driver::with_prediction_model(mpc, &shipped_model()).expect("valid settings and model"),
            "mpc",
        ),
    ]
}

/// Brake presses (from released) that go above [`APPLICATION_PCT`], begun at or after `from_s`.
fn brake_applications(records: &[Record], from_s: f64) -> Vec<(f64, f64)> {
    let mut applications = Vec::new();
    let mut press: Option<(f64, f64)> = None;
    for r in records {
        let brake_pct = r.out.brake_pedal_pct;
        if brake_pct <= 0.0 {
            if let Some((start_s, peak_pct)) = press.take() {
                if start_s >= from_s && peak_pct > APPLICATION_PCT {
                    applications.push((start_s, peak_pct));
                }
            }
            continue;
        }
        let (_, peak_pct) = press.get_or_insert((r.time_s, 0.0));
        *peak_pct = peak_pct.max(brake_pct);
    }
    if let Some((start_s, peak_pct)) = press {
        if start_s >= from_s && peak_pct > APPLICATION_PCT {
            applications.push((start_s, peak_pct));
        }
    }
    applications
}

/// Builds a fresh plant.
type MakePlant = fn() -> Box<dyn Plant>;

#[test]
fn no_driver_brakes_at_a_steady_85_kmh_on_a_flat_road() {
    let plants: [(MakePlant, &str); 2] = [
        (|| Box::new(Truck::at_rest()), "test truck"),
        (|| Box::new(reference_truck(None)), "reference truck"),
    ];
    // The suite's metric lets 20 s of run-in pass after the desired speed became steady.
    let from_s = ramp_end_s() + 20.0;
    let mut failures = Vec::new();
    for (make_plant, plant_name) in plants {
        for (driver, name) in drivers() {
            let mut plant = make_plant();
            let records = run_driver(
                driver,
                plant.as_mut(),
                &desired_mps,
                ramp_end_s() + CRUISE_S,
            );
            let applications = brake_applications(&records, from_s);
            if !applications.is_empty() {
                failures.push(format!("{name} on the {plant_name}: {applications:.1?}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "brake applications at steady cruise (start s, peak %): {failures:#?}"
    );
}
