//! The MPC driver through the public API, with the shipped prediction model (the simplified vehicle's model
//! file, identified from the 9 L, 40 t reference truck): one pedal at a time and the human limits under
//! random desired speeds, the PID fallback when Clarabel does not solve, settling on the reference truck,
//! and the settings it refuses.

mod common;

use common::{
    level_at, random_levels, reference_truck, run_driver, shipped_model, Plant, Record, Truck,
    Xorshift,
};
use driver_model::{
    mpc::MpcSettings, pid_driver::PidSettings, CommonSettings, ControllerKind, Driver,
    DriverInputs, DriverOutputs, DriverSettings, PREVIEW_POINTS,
};

const KMH_PER_MPS: f64 = 3.6;

fn mpc() -> DriverSettings {
    DriverSettings {
        controller: ControllerKind::Mpc,
        ..Default::default()
    }
}

fn mpc_driver(settings: DriverSettings) -> Driver {
    Driver::with_prediction_model(settings, &shipped_model()).expect("valid settings and model")
}

/// One pedal at a time, the press and release rates, and the foot-transfer gap, over a run's records.
fn check_human_limits(settings: &DriverSettings, records: &[Record], name: &str) -> usize {
    let ts = settings.common.sample_time_s;
    let press_step = settings.common.pedal_press_rate_pct_per_s * ts;
    let release_step = settings.common.pedal_release_rate_pct_per_s * ts;
    let mut switches = 0;
    let mut released: Option<(f64, bool)> = None;
    for pair in records.windows(2) {
        let (before, now) = (pair[0].out, pair[1].out);
        for pedal in [now.accelerator_pedal_pct, now.brake_pedal_pct] {
            assert!(
                pedal.is_finite() && (0.0..=100.0).contains(&pedal),
                "{name}: pedal {pedal}"
            );
        }
        assert!(
            now.accelerator_pedal_pct == 0.0 || now.brake_pedal_pct == 0.0,
            "{name}: both pedals pressed at {} s",
            pair[1].time_s
        );
        for (b, n) in [
            (before.accelerator_pedal_pct, now.accelerator_pedal_pct),
            (before.brake_pedal_pct, now.brake_pedal_pct),
        ] {
            assert!(n - b <= press_step + 1e-9, "{name}: press rate");
            assert!(b - n <= release_step + 1e-9, "{name}: release rate");
        }
        if before.accelerator_pedal_pct > 0.0 && now.accelerator_pedal_pct == 0.0 {
            released = Some((pair[1].time_s, true));
        }
        if before.brake_pedal_pct > 0.0 && now.brake_pedal_pct == 0.0 {
            released = Some((pair[1].time_s, false));
        }
        let pressed_gas = before.accelerator_pedal_pct == 0.0 && now.accelerator_pedal_pct > 0.0;
        let pressed_brake = before.brake_pedal_pct == 0.0 && now.brake_pedal_pct > 0.0;
        if let Some((released_s, was_gas)) = released {
            if (pressed_gas && !was_gas) || (pressed_brake && was_gas) {
                switches += 1;
                let gap_s = pair[1].time_s - released_s;
                assert!(
                    gap_s >= settings.common.foot_transfer_time_s - 1e-9,
                    "{name}: foot transfer {gap_s} s"
                );
            }
        }
    }
    switches
}

#[test]
fn pedals_never_overlap_under_a_random_desired_speed_sequence() {
    let settings = mpc();
    let mut switches = 0;
    // A seed per plant, 150 s each (about 15 levels): the MPC is slow in an unoptimised test build.
    let plants: [(Box<dyn Plant>, &str, u64); 2] = [
        (Box::new(Truck::at_rest()), "test truck", 1),
        (Box::new(reference_truck(None)), "reference truck", 2),
    ];
    for (mut plant, plant_name, seed) in plants {
        let levels = random_levels(seed * 7919, 150.0);
        let records = run_driver(
            mpc_driver(settings.clone()),
            plant.as_mut(),
            &|t| level_at(&levels, t),
            150.0,
        );
        switches += check_human_limits(&settings, &records, &format!("seed {seed}, {plant_name}"));
    }
    assert!(
        switches > 5,
        "only {switches} pedal switches were exercised"
    );
}

#[test]
fn pedals_never_overlap_in_open_loop_with_random_inputs() {
    // No plant at all: random desired speeds, measured speeds and gears every sample, the worst a master can
    // feed. The programs must still give one pedal at a time within 0-100 %.
    let settings = mpc();
    let mut driver = mpc_driver(settings.clone());
    let mut rng = Xorshift(42);
    let mut records = Vec::new();
    let mut desired = 10.0;
    for k in 0..2500 {
        if k % 150 == 0 {
            desired = 25.0 * rng.unit();
        }
        let speed_mps = (desired + 6.0 * (rng.unit() - 0.5)).max(0.0);
        let gear = if rng.unit() < 0.05 {
            0
        } else {
            1 + (rng.unit() * 12.0) as i32
        };
        let out = driver.sample(&DriverInputs {
            desired_speed_mps: desired,
            desired_speed_ahead_mps: [desired; PREVIEW_POINTS],
            speed_mps,
            gear,
            engine_speed_rpm: 600.0 + 1200.0 * rng.unit(),
        });
        records.push(Record {
            time_s: k as f64 * settings.common.sample_time_s,
            desired_mps: desired,
            speed_mps,
            gear,
            out,
        });
    }
    check_human_limits(&settings, &records, "open loop");
}

#[test]
fn a_solver_that_does_not_solve_hands_each_sample_to_the_pid_law() {
    // One interior-point iteration is never enough: every program ends with MaxIterations. The MPC then drives
    // exactly as the PID driver with the same settings would, and says so.
    let failing = DriverSettings {
        mpc: MpcSettings {
            max_iterations: 1,
            ..mpc().mpc
        },
        ..mpc()
    };
    let pid = DriverSettings {
        controller: ControllerKind::Pid,
        ..failing.clone()
    };
    let mut with_fallback = mpc_driver(failing);
    let mut plain_pid = Driver::new(pid).expect("valid settings");
    let mut truck = Truck::at_rest();
    let desired = |t: f64| if t < 60.0 { 15.0 } else { 5.0 };
    for k in 0..6000 {
        let t_s = k as f64 * 0.02;
        let inputs = common::inputs_at(&desired, t_s, 0.5, &truck);
        let out: DriverOutputs = with_fallback.sample(&inputs);
        assert_eq!(out, plain_pid.sample(&inputs), "at {t_s} s");
        assert!(out.accelerator_pedal_pct.is_finite() && out.brake_pedal_pct.is_finite());
        truck.advance(0.02, out.accelerator_pedal_pct, out.brake_pedal_pct);
    }
    let stats = with_fallback.mpc_stats().expect("an MPC");
    assert_eq!(stats.fallback_samples, stats.samples);
    assert_eq!(stats.first_failure, Some("MaxIterations"));
    assert!(
        truck.speed_mps > 4.0 && truck.speed_mps < 6.0,
        "the PID law drove"
    );
}

#[test]
fn a_working_solver_never_falls_back() {
    let mut truck = reference_truck(None);
    let driver = mpc_driver(mpc());
    let records = run_driver(
        driver,
        &mut truck,
        &|t| if t < 5.0 { 0.0 } else { 18.0 },
        60.0,
    );
    assert!(records
        .iter()
        .all(|r| r.out.accelerator_pedal_pct.is_finite()));
    let mut driver = mpc_driver(mpc());
    let mut truck = reference_truck(None);
    for k in 0..3000 {
        let inputs = common::inputs_at(
            &|t| 15.0 + 5.0 * (t / 7.0).sin(),
            k as f64 * 0.02,
            0.5,
            &truck,
        );
        let out = driver.sample(&inputs);
        truck.advance(0.02, out.accelerator_pedal_pct, out.brake_pedal_pct);
    }
    let stats = driver.mpc_stats().expect("an MPC");
    assert_eq!(stats.fallback_samples, 0, "{stats:?}");
    assert!(stats.programs_solved >= stats.samples);
}

#[test]
fn mpc_settles_within_0_3_kmh_on_the_reference_truck() {
    // The model was identified on this truck; the observer's integrating disturbances must leave no offset.
    let desired_mps = 20.0;
    let mut truck = reference_truck(None);
    let records = run_driver(mpc_driver(mpc()), &mut truck, &|_| desired_mps, 150.0);
    let largest_kmh = records
        .iter()
        .filter(|r| r.time_s >= 90.0)
        .map(|r| (r.speed_mps - desired_mps).abs() * KMH_PER_MPS)
        .fold(0.0, f64::max);
    assert!(largest_kmh < 0.3, "{largest_kmh} km/h off after 90 s");
}

#[test]
fn mpc_settles_on_a_truck_it_was_not_identified_on() {
    // The point-mass test truck differs from the model's (efficiency, rotating mass, torque lag, full-load
    // curve); a grade of 2 % on top. The observer learns the gain and the disturbance.
    let mut truck = Truck::at_rest();
    truck.grade = 0.02;
    let records = run_driver(mpc_driver(mpc()), &mut truck, &|_| 15.0, 150.0);
    let largest_kmh = records
        .iter()
        .filter(|r| r.time_s >= 100.0)
        .map(|r| (r.speed_mps - 15.0).abs() * KMH_PER_MPS)
        .fold(0.0, f64::max);
    assert!(largest_kmh < 0.3, "{largest_kmh} km/h off after 100 s");
}

#[test]
fn the_mpc_needs_its_model_and_a_matching_sample_time() {
    let error = Driver::new(mpc()).expect_err("no model");
    assert_eq!(error.parameters(), ["model_file"]);
    let error = Driver::with_prediction_model(
        DriverSettings {
            common: CommonSettings {
                sample_time_s: 0.03,
                ..mpc().common
            },
            ..mpc()
        },
        &shipped_model(),
    )
    .expect_err("0.03 s does not divide 0.1 s");
    assert_eq!(error.parameters(), ["sample_time"], "{error}");
    for sample_time_s in [0.01, 0.02, 0.05, 0.1, 0.2] {
        Driver::with_prediction_model(
            DriverSettings {
                common: CommonSettings {
                    sample_time_s,
                    ..mpc().common
                },
                ..mpc()
            },
            &shipped_model(),
        )
        .unwrap_or_else(|e| panic!("{sample_time_s} s: {e}"));
    }
    let mut broken = shipped_model();
    broken.linear.a[0][0] = f64::NAN;
    let error = Driver::with_prediction_model(mpc(), &broken).expect_err("a NaN in A");
    assert_eq!(error.parameters(), ["model_file"]);
    assert!(error.to_string().contains("linear.a[0][0]"), "{error}");
}

#[test]
fn more_moves_than_driver_samples_in_the_horizon_are_refused() {
    let settings = DriverSettings {
        common: CommonSettings {
            sample_time_s: 0.5,
            ..mpc().common
        },
        mpc: MpcSettings {
            horizon_s: 2.0,
            control_moves: 8,
            ..mpc().mpc
        },
        ..mpc()
    };
    let error = Driver::with_prediction_model(settings, &shipped_model())
        .expect_err("8 moves in 4 samples");
    assert_eq!(error.parameters(), ["mpc_control_moves"], "{error}");
}

#[test]
fn a_driver_sample_time_slower_than_the_model_works() {
    // 0.2 s driver samples on the 0.1 s model: two model steps per sample.
    let settings = DriverSettings {
        common: CommonSettings {
            sample_time_s: 0.2,
            ..mpc().common
        },
        pid: PidSettings {
            pedal_filter_max_step_pct: 30.0,
            ..mpc().pid
        },
        ..mpc()
    };
    let mut truck = reference_truck(None);
    let records = run_driver(mpc_driver(settings.clone()), &mut truck, &|_| 15.0, 120.0);
    check_human_limits(&settings, &records, "0.2 s samples");
    let last = records.last().expect("records");
    assert!(
        (last.speed_mps - 15.0).abs() * KMH_PER_MPS < 0.5,
        "{} m/s",
        last.speed_mps
    );
}

#[test]
fn reset_gives_the_same_mpc_run_again() {
    let mut driver = mpc_driver(mpc());
    let run = |driver: &mut Driver| -> Vec<DriverOutputs> {
        let mut truck = Truck::at_rest();
        (0..1500)
            .map(|k| {
                let inputs = common::inputs_at(
                    &|t| if t < 2.0 { 0.0 } else { 12.0 },
                    k as f64 * 0.02,
                    0.5,
                    &truck,
                );
                let out = driver.sample(&inputs);
                truck.advance(0.02, out.accelerator_pedal_pct, out.brake_pedal_pct);
                out
            })
            .collect()
    };
    let first = run(&mut driver);
    driver.reset();
    assert_eq!(run(&mut driver), first);
    assert_eq!(driver.mpc_stats().map(|s| s.samples), Some(1500));
}

#[test]
fn the_observer_learns_the_16_litre_engines_gas_gain_at_a_launch() {
    // The shipped model is the 9 L truck's; the 16 L pulls about twice as hard on the same pedal. The observer
    // must learn that within the first half minute of a launch (until it has, the MPC presses for a weaker
    // truck than the one it drives: docs/suite.md, "Why the MPC's foot is busy").
    use vehicle_model::{EngineKind, ReferenceTruck, TruckParams};
    let mut truck = ReferenceTruck::new(TruckParams {
        engine: EngineKind::Dc16,
        ..TruckParams::default()
    })
    .expect("valid truck");
    let mut driver = mpc_driver(mpc());
    // 0.5 m/s² from 2 s up to 50 km/h, then held.
    let desired = |t_s: f64| (0.5 * (t_s - 2.0)).clamp(0.0, 50.0 / KMH_PER_MPS);
    let mut gain_every_5_s = Vec::new();
    common::run_watched(&mut driver, &mut truck, &desired, 30.0, |driver, record| {
        // Every 5 s, on the sample's own grid (20 ms: 250 samples).
        if (record.time_s / 5.0 - (record.time_s / 5.0).round()).abs() < 1e-9 {
            let mpc = driver
                .controller::<driver_model::controllers::mpc::MpcDriver>()
                .expect("an MPC driver");
            gain_every_5_s.push((record.time_s, mpc.gas_gain()));
        }
    });
    println!("gas gain learnt (t s, gain): {gain_every_5_s:.2?}");
    let &(_, last) = gain_every_5_s.last().expect("samples");
    assert!(
        (1.6..3.0).contains(&last),
        "the 16 L engine's gain learnt as {last:.2} after 25 s: {gain_every_5_s:.2?}"
    );
}
