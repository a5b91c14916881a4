//! The driver's behaviours the issue lists, through the public API: the human limits (one pedal, foot
//! transfer, press and release rates, reaction time), the stuck-in-neutral sequence and settings checks.

mod common;

use std::f64::consts::PI;

use common::{level_at, random_levels, run, Record, Truck, Xorshift};
use driver_model::{
    pi_ff::PiFfSettings,
    pid_driver::{PidDriver, PidSettings},
    ActivePedal, CommonSettings, ControllerKind, Driver, DriverInputs, DriverOutputs,
    DriverSettings, PREVIEW_POINTS,
};

/// Every controller the driver offers, with the human limits on where they are optional, and the internal driver.
fn every_controller(base: &DriverSettings) -> [(DriverSettings, &'static str); 3] {
    [
        (
            DriverSettings {
                controller: ControllerKind::Pid,
                ..base.clone()
            },
            "pid",
        ),
        (
            DriverSettings {
                controller: ControllerKind::PiFeedForward,
                pi_ff: PiFfSettings {
                    human_limits: true,
                    ..base.pi_ff
                },
                ..base.clone()
            },
            "pi_ff human",
        ),
        (
            DriverSettings {
                controller: ControllerKind::PiFeedForward,
                pi_ff: PiFfSettings {
                    human_limits: false,
                    ..base.pi_ff
                },
                ..base.clone()
            },
            "pi_ff",
        ),
    ]
}

/// Closed-loop runs on the test truck over random desired-speed sequences (several seeds).
fn random_runs(settings: &DriverSettings) -> Vec<Vec<Record>> {
    (1..=3u64)
        .map(|seed| {
            let levels = random_levels(seed * 7919, 300.0);
            run(
                settings.clone(),
                &mut Truck::at_rest(),
                &|t| level_at(&levels, t),
                300.0,
            )
        })
        .collect()
}

/// The driver fed straight, without a plant: random desired speeds and random measurements, every sample.
fn random_open_loop(settings: DriverSettings, seed: u64, samples: usize) -> Vec<DriverOutputs> {
    let mut driver = Driver::new(settings).expect("valid settings");
    let mut rng = Xorshift(seed);
    let mut desired_mps = 10.0;
    let mut speed_mps = 10.0;
    (0..samples)
        .map(|_| {
            if rng.unit() < 0.02 {
                desired_mps = 25.0 * rng.unit();
            }
            speed_mps =
                (speed_mps + 0.4 * (rng.unit() - 0.5) + 0.01 * (desired_mps - speed_mps)).max(0.0);
            let gear = if rng.unit() < 0.01 { 0 } else { 8 };
            driver.sample(&DriverInputs {
                desired_speed_mps: desired_mps,
                desired_speed_ahead_mps: [desired_mps; PREVIEW_POINTS],
                speed_mps,
                gear,
                engine_speed_rpm: 1200.0,
            })
        })
        .collect()
}

/// The engine speed in 12th gear (the gas gains' reference ratio) at `speed_mps`.
fn rpm_in_top_gear(speed_mps: f64) -> f64 {
    speed_mps * 2.64 / 0.492 * 60.0 / (2.0 * PI)
}

fn steady_inputs(desired_mps: f64, speed_mps: f64, gear: i32) -> DriverInputs {
    DriverInputs {
        desired_speed_mps: desired_mps,
        desired_speed_ahead_mps: [desired_mps; PREVIEW_POINTS],
        speed_mps,
        gear,
        engine_speed_rpm: if gear == 0 {
            600.0
        } else {
            rpm_in_top_gear(speed_mps)
        },
    }
}

/// The gaps [s] between one pedal reaching 0 and the other pedal rising above 0.
fn foot_transfer_gaps_s(outputs: &[DriverOutputs], sample_time_s: f64) -> Vec<f64> {
    let mut gaps = Vec::new();
    let mut released: Option<(usize, bool)> = None; // (sample, it was the accelerator)
    for (k, pair) in outputs.windows(2).enumerate() {
        let (before, now) = (pair[0], pair[1]);
        if before.accelerator_pedal_pct > 0.0 && now.accelerator_pedal_pct == 0.0 {
            released = Some((k + 1, true));
        }
        if before.brake_pedal_pct > 0.0 && now.brake_pedal_pct == 0.0 {
            released = Some((k + 1, false));
        }
        let pressed_gas = before.accelerator_pedal_pct == 0.0 && now.accelerator_pedal_pct > 0.0;
        let pressed_brake = before.brake_pedal_pct == 0.0 && now.brake_pedal_pct > 0.0;
        if let Some((at, was_gas)) = released {
            if (pressed_gas && !was_gas) || (pressed_brake && was_gas) {
                gaps.push((k + 1 - at) as f64 * sample_time_s);
            }
        }
    }
    gaps
}

#[test]
fn lock_never_lets_both_pedals_be_above_zero() {
    for (settings, name) in every_controller(&DriverSettings::default()) {
        let mut samples = 0;
        for records in random_runs(&settings) {
            for r in &records {
                assert!(
                    r.out.accelerator_pedal_pct == 0.0 || r.out.brake_pedal_pct == 0.0,
                    "{name} at {} s",
                    r.time_s
                );
            }
            samples += records.len();
        }
        for seed in 1..=3 {
            for out in random_open_loop(settings.clone(), seed, 20_000) {
                assert!(
                    out.accelerator_pedal_pct == 0.0 || out.brake_pedal_pct == 0.0,
                    "{name} open loop"
                );
            }
        }
        assert!(samples > 40_000);
    }
}

#[test]
fn foot_transfer_gap_holds() {
    for transfer_s in [0.4, 0.17] {
        let base = DriverSettings {
            common: CommonSettings {
                foot_transfer_time_s: transfer_s,
                ..CommonSettings::DEFAULT
            },
            ..Default::default()
        };
        for (settings, name) in every_controller(&base).into_iter().take(2) {
            let ts = settings.common.sample_time_s;
            let mut gaps = Vec::new();
            for records in random_runs(&settings) {
                let outputs: Vec<DriverOutputs> = records.iter().map(|r| r.out).collect();
                gaps.extend(foot_transfer_gaps_s(&outputs, ts));
            }
            gaps.extend(foot_transfer_gaps_s(
                &random_open_loop(settings.clone(), 5, 20_000),
                ts,
            ));
            assert!(gaps.len() > 20, "{name}: only {} pedal changes", gaps.len());
            let shortest_s = gaps.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                shortest_s >= transfer_s - 1e-9,
                "{name}: a gap of {shortest_s} s < {transfer_s} s"
            );
        }
    }
}

/// Largest per-sample rise and fall of either pedal over the outputs [%].
fn largest_steps_pct(outputs: &[DriverOutputs]) -> (f64, f64) {
    let mut rise: f64 = 0.0;
    let mut fall: f64 = 0.0;
    for pair in outputs.windows(2) {
        for (b, n) in [
            (pair[0].accelerator_pedal_pct, pair[1].accelerator_pedal_pct),
            (pair[0].brake_pedal_pct, pair[1].brake_pedal_pct),
        ] {
            rise = rise.max(n - b);
            fall = fall.max(b - n);
        }
    }
    (rise, fall)
}

/// Per controller: the output sequences of several runs (kept apart: a step between runs is no pedal move).
type RunsOf = Vec<Vec<DriverOutputs>>;

fn rate_limited_outputs(
    press_pct_per_s: f64,
    release_pct_per_s: f64,
) -> Vec<(RunsOf, f64, &'static str)> {
    let base = DriverSettings {
        common: CommonSettings {
            pedal_press_rate_pct_per_s: press_pct_per_s,
            pedal_release_rate_pct_per_s: release_pct_per_s,
            ..CommonSettings::DEFAULT
        },
        // A filter that lets big steps through, so that only the final stage can hold the rates.
        pid: PidSettings {
            pedal_filter_max_step_pct: 100.0,
            pedal_filter_time_constant_s: 0.0,
            ..PidSettings::DEFAULT
        },
        ..Default::default()
    };
    every_controller(&base)
        .into_iter()
        .take(2)
        .map(|(settings, name)| {
            let ts = settings.common.sample_time_s;
            let mut runs: RunsOf = random_runs(&settings)
                .iter()
                .map(|records| records.iter().map(|r| r.out).collect())
                .collect();
            runs.push(random_open_loop(settings, 9, 20_000));
            (runs, ts, name)
        })
        .collect()
}

#[test]
fn press_rate_limit_holds() {
    for (runs, ts, name) in rate_limited_outputs(60.0, 400.0) {
        let rise = runs
            .iter()
            .map(|outputs| largest_steps_pct(outputs).0)
            .fold(0.0, f64::max);
        assert!(
            rise <= 60.0 * ts + 1e-9,
            "{name}: pressed {rise} % in one sample"
        );
        assert!(
            rise >= 60.0 * ts - 1e-9,
            "{name}: the limit was never reached, the test proves nothing"
        );
    }
}

#[test]
fn release_rate_limit_holds() {
    for (runs, ts, name) in rate_limited_outputs(400.0, 60.0) {
        let fall = runs
            .iter()
            .map(|outputs| largest_steps_pct(outputs).1)
            .fold(0.0, f64::max);
        assert!(
            fall <= 60.0 * ts + 1e-9,
            "{name}: released {fall} % in one sample"
        );
        assert!(
            fall >= 60.0 * ts - 1e-9,
            "{name}: the limit was never reached, the test proves nothing"
        );
    }
}

#[test]
fn internal_driver_steps_its_pedals_without_human_limits() {
    let settings = DriverSettings {
        controller: ControllerKind::PiFeedForward,
        ..Default::default()
    };
    let mut driver = Driver::new(settings).expect("valid settings");
    assert_eq!(driver.reaction_delay_samples(), 0);
    // Much too fast: full braking at the first sample, no ramp, no foot transfer.
    let out = driver.sample(&steady_inputs(10.0, 20.0, 12));
    assert_eq!(out.brake_pedal_pct, 100.0);
    assert_eq!(out.active_pedal, ActivePedal::Brake);
    let out = driver.sample(&steady_inputs(20.0, 10.0, 12));
    assert_eq!(
        (out.accelerator_pedal_pct, out.brake_pedal_pct),
        (100.0, 0.0)
    );
}

/// A PID with only a proportional part and no filter lag: the output answers the perceived speed directly, and
/// holds still while the speed does.
fn proportional_pid(reaction_time_s: f64) -> DriverSettings {
    DriverSettings {
        common: CommonSettings {
            reaction_time_s,
            ..CommonSettings::DEFAULT
        },
        pid: PidSettings {
            gas_ki: 0.0,
            gas_kd: 0.0,
            gas_kp: 20.0,
            pedal_filter_time_constant_s: 0.0,
            pedal_filter_max_step_pct: 100.0,
            ..PidSettings::DEFAULT
        },
        ..Default::default()
    }
}

/// Samples from a step of the measured speed until the first change of the pedals.
fn samples_until_response(settings: DriverSettings) -> usize {
    let mut driver = Driver::new(settings).expect("valid settings");
    let mut steady = DriverOutputs {
        accelerator_pedal_pct: -1.0,
        brake_pedal_pct: -1.0,
        active_pedal: ActivePedal::None,
    };
    for _ in 0..500 {
        steady = driver.sample(&steady_inputs(15.0, 14.9, 12));
    }
    assert_eq!(
        driver.sample(&steady_inputs(15.0, 14.9, 12)),
        steady,
        "not steady before the step"
    );
    (0..100)
        .find(|_| driver.sample(&steady_inputs(15.0, 14.95, 12)) != steady)
        .expect("the driver answers the step")
}

#[test]
fn reaction_time_delays_the_response_by_the_configured_time() {
    for (reaction_s, samples) in [(0.0, 0), (0.1, 5), (0.16, 8), (0.3, 15)] {
        assert_eq!(
            samples_until_response(proportional_pid(reaction_s)),
            samples,
            "reaction time {reaction_s} s"
        );
    }
    // The same delay for the PI + FF with human limits; none for the internal driver.
    let pi_ff = |human_limits| DriverSettings {
        controller: ControllerKind::PiFeedForward,
        pi_ff: PiFfSettings {
            human_limits,
            ki: 0.0,
            ..PiFfSettings::DEFAULT
        },
        ..Default::default()
    };
    assert_eq!(samples_until_response(pi_ff(true)), 8);
    assert_eq!(samples_until_response(pi_ff(false)), 0);
}

/// Cruising on the gas, then `neutral_s` in neutral, then the gear back: the outputs and the gas integrals.
fn neutral_episode(
    settings: DriverSettings,
    neutral_s: f64,
) -> (Vec<DriverOutputs>, Vec<f64>, usize, usize) {
    let mut driver = Driver::new(settings).expect("valid settings");
    let ts = driver.settings().common.sample_time_s;
    let cruise = (10.0 / ts) as usize;
    let neutral = (neutral_s / ts) as usize;
    let after = (5.0 / ts) as usize;
    let mut outputs = Vec::new();
    let mut integrals = Vec::new();
    for k in 0..cruise + neutral + after {
        let gear = if k >= cruise && k < cruise + neutral {
            0
        } else {
            12
        };
        outputs.push(driver.sample(&steady_inputs(15.0, 14.9, gear)));
        integrals.push(
            driver
                .controller::<PidDriver>()
                .map_or(0.0, |pid| pid.gas_integral_pct()),
        );
    }
    (outputs, integrals, cruise, cruise + neutral)
}

/// The PID driver with gains that leave the gas inside its range while cruising slightly slow.
fn cruising_pid() -> DriverSettings {
    DriverSettings {
        pid: PidSettings {
            gas_kp: 20.0,
            gas_ki: 2.0,
            gas_kd: 0.0,
            ..PidSettings::DEFAULT
        },
        ..Default::default()
    }
}

#[test]
fn neutral_stuck_sequence_releases_the_gas_and_represses_it_once_a_gear_is_engaged() {
    // The default retry wait (1 s) is shorter than the fault: the gear's return is what ends the release.
    let settings = cruising_pid();
    let ts = settings.common.sample_time_s;
    let reaction = (settings.common.reaction_time_s / ts).round() as usize;
    let stuck = (settings.common.neutral_stuck_time_s / ts).round() as usize;
    let (outputs, integrals, neutral_from, neutral_to) = neutral_episode(settings, 5.0);
    let gas = |k: usize| outputs[k].accelerator_pedal_pct;
    assert!(gas(neutral_from) > 0.0);
    // A normal shift: the driver keeps the gas (perceived late, then up to the stuck time).
    assert!(
        gas(neutral_from + reaction + stuck - 1) > 0.0,
        "released during what may be a normal shift"
    );
    // Stuck: the gas goes to 0 at the release rate and stays there while the gearbox is in neutral.
    let released = (neutral_from..neutral_to)
        .find(|&k| gas(k) == 0.0)
        .expect("the gas is released");
    assert!(
        released <= neutral_from + reaction + stuck + 1 + (gas(neutral_from) / 4.0).ceil() as usize
    );
    assert!(
        (released..neutral_to + reaction).all(|k| gas(k) == 0.0),
        "gas pressed while stuck in neutral"
    );
    // The gear is back: pressed again once perceived, and the integral did not wind up meanwhile.
    assert!(
        gas(neutral_to + reaction + 1) > 0.0,
        "the gas is not pressed again"
    );
    // (Sample neutral_from + reaction is the first to perceive neutral, neutral_to + reaction the first to
    // perceive the gear again.)
    assert_eq!(
        integrals[neutral_to + reaction - 1],
        integrals[neutral_from + reaction - 1]
    );
}

#[test]
fn neutral_stuck_driver_never_retries_into_a_gearbox_still_in_neutral() {
    // Thesis 4.2 retried by pressing; this driver sees the gear, so it waits for one instead of pressing into
    // neutral, however long the gearbox stays there.
    let settings = cruising_pid();
    let ts = settings.common.sample_time_s;
    let reaction = (settings.common.reaction_time_s / ts).round() as usize;
    let (outputs, _, neutral_from, neutral_to) = neutral_episode(settings, 30.0);
    let gas = |k: usize| outputs[k].accelerator_pedal_pct;
    let released = (neutral_from..neutral_to)
        .find(|&k| gas(k) == 0.0)
        .expect("the gas is released");
    assert!(
        (released..neutral_to + reaction).all(|k| gas(k) == 0.0),
        "pressed the gas while the gearbox was still in neutral"
    );
    assert!(
        gas(neutral_to + reaction + 1) > 0.0,
        "pressed again once the gear is back"
    );
}

#[test]
fn settings_out_of_range_are_refused_naming_the_parameter() {
    let cases: [(&str, DriverSettings); 5] = [
        (
            "sample_time",
            DriverSettings {
                common: CommonSettings {
                    sample_time_s: -0.02,
                    ..CommonSettings::DEFAULT
                },
                ..Default::default()
            },
        ),
        (
            "foot_transfer_time",
            DriverSettings {
                common: CommonSettings {
                    foot_transfer_time_s: 9.0,
                    ..CommonSettings::DEFAULT
                },
                ..Default::default()
            },
        ),
        (
            "pedal_press_rate",
            DriverSettings {
                common: CommonSettings {
                    pedal_press_rate_pct_per_s: 0.0,
                    ..CommonSettings::DEFAULT
                },
                ..Default::default()
            },
        ),
        (
            "reaction_time",
            DriverSettings {
                common: CommonSettings {
                    reaction_time_s: f64::NAN,
                    ..CommonSettings::DEFAULT
                },
                ..Default::default()
            },
        ),
        (
            "neutral_stuck_time",
            DriverSettings {
                common: CommonSettings {
                    neutral_stuck_time_s: 0.0,
                    ..CommonSettings::DEFAULT
                },
                ..Default::default()
            },
        ),
    ];
    for (parameter, settings) in cases {
        match Driver::new(settings) {
            Err(error) => assert_eq!(error.parameters(), [parameter], "{error}"),
            Ok(_) => panic!("{parameter}: accepted"),
        }
    }
}

#[test]
fn reset_gives_the_same_run_again() {
    let mut driver = Driver::new(DriverSettings::default()).unwrap();
    let inputs: Vec<DriverInputs> = (0..2000)
        .map(|k| steady_inputs(15.0, 10.0 + k as f64 * 0.002, 12))
        .collect();
    let first: Vec<DriverOutputs> = inputs.iter().map(|i| driver.sample(i)).collect();
    driver.reset();
    let second: Vec<DriverOutputs> = inputs.iter().map(|i| driver.sample(i)).collect();
    assert_eq!(first, second);
}
