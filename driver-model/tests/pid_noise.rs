//! The PID under noise on the measured speed (issue 12): white noise of sigma 0.1 m/s on the speed it measures,
//! on the step test with the test truck. The low-pass on its derivative (`derivative_filter_time_constant`)
//! takes part of the derivative's share of the noise off the pedals: at its default (0.05 s) the reversals per
//! km under noise fall by a quarter or more, the clean run's do not rise. What stays is the proportional term's share (500 %/(m/s) x 0.1 m/s), which
//! a filter on the derivative cannot remove: the noisy run keeps about 200 x the clean run's reversals
//! (`cargo test -p driver-model --test pid_noise -- --ignored --nocapture` prints them per time constant).

mod common;

use common::{run, staircase, Plant, Record, Truck, Xorshift};
use driver_model::{pid_driver::PidSettings, DriverSettings};

/// The test truck with Gaussian white noise of `sigma_mps` on the speed the driver reads (a new draw each
/// driver sample); the truck itself drives on its true speed.
struct NoisySpeed {
    truck: Truck,
    sigma_mps: f64,
    noise: Xorshift,
    noise_mps: f64,
}

impl NoisySpeed {
    fn new(sigma_mps: f64) -> Self {
        Self {
            truck: Truck::at_rest(),
            sigma_mps,
            noise: Xorshift(0x9E37_79B9_7F4A_7C15),
            noise_mps: 0.0,
        }
    }
}

impl Plant for NoisySpeed {
    fn speed_mps(&self) -> f64 {
        self.truck.speed_mps + self.noise_mps
    }
    fn gear(&self) -> i32 {
        self.truck.gear
    }
    fn engine_speed_rpm(&self) -> f64 {
        self.truck.engine_speed_rpm()
    }
    fn advance(&mut self, duration_s: f64, accelerator_pct: f64, brake_pct: f64) {
        Plant::advance(&mut self.truck, duration_s, accelerator_pct, brake_pct);
        // Box-Muller.
        let (u1, u2) = (self.noise.unit().max(1e-300), self.noise.unit());
        self.noise_mps =
            self.sigma_mps * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
    }
}

/// Direction changes beyond 1 % (the suite's `pedal_reversal_dead_band_pct`) of one pedal's trace.
fn reversals(position_pct: impl Iterator<Item = f64>) -> usize {
    const DEAD_BAND_PCT: f64 = 1.0;
    let mut count = 0;
    let mut direction = 0.0;
    let mut extreme = f64::NAN;
    for position in position_pct {
        if extreme.is_nan() {
            extreme = position;
            continue;
        }
        let moved = position - extreme;
        if direction == 0.0 {
            if moved.abs() > DEAD_BAND_PCT {
                direction = moved.signum();
                extreme = position;
            }
        } else if moved * direction > 0.0 {
            extreme = position;
        } else if -moved * direction > DEAD_BAND_PCT {
            count += 1;
            direction = -direction;
            extreme = position;
        }
    }
    count
}

/// Both pedals' reversals per km of the desired speed's distance over the step test.
fn reversals_per_km(records: &[Record], sample_time_s: f64) -> f64 {
    let distance_km = records.iter().map(|r| r.desired_mps).sum::<f64>() * sample_time_s / 1000.0;
    let gas = reversals(records.iter().map(|r| r.out.accelerator_pedal_pct));
    let brake = reversals(records.iter().map(|r| r.out.brake_pedal_pct));
    (gas + brake) as f64 / distance_km
}

/// The step test with the PID of `pid`, without and with 0.1 m/s of noise: reversals per km of each.
fn clean_and_noisy(pid: PidSettings) -> (f64, f64) {
    let settings = DriverSettings {
        pid,
        ..DriverSettings::default()
    };
    let ts = settings.common.sample_time_s;
    let clean = run(settings.clone(), &mut Truck::at_rest(), &staircase, 350.0);
    let noisy = run(settings, &mut NoisySpeed::new(0.1), &staircase, 350.0);
    (reversals_per_km(&clean, ts), reversals_per_km(&noisy, ts))
}

#[test]
fn the_derivative_filter_takes_the_derivatives_share_of_speed_noise_off_the_pedals() {
    let raw = PidSettings {
        derivative_filter_time_constant_s: 0.0,
        ..PidSettings::DEFAULT
    };
    let (raw_clean, raw_noisy) = clean_and_noisy(raw);
    let (clean, noisy) = clean_and_noisy(PidSettings::DEFAULT);
    println!(
        "PID on the step test, reversals/km: raw derivative {raw_clean:.1} clean, {raw_noisy:.1} with 0.1 m/s noise; \
         filtered ({} s) {clean:.1} clean, {noisy:.1} with the noise",
        PidSettings::DEFAULT.derivative_filter_time_constant_s
    );
    assert!(
        noisy <= 0.75 * raw_noisy,
        "{noisy:.1} reversals/km with the filter against {raw_noisy:.1} without"
    );
    assert!(
        clean <= raw_clean,
        "the filter made the clean run busier: {clean:.1} against {raw_clean:.1} reversals/km"
    );
}

#[test]
#[ignore = "exploration: prints the ratio for a range of time constants"]
fn derivative_filter_sweep() {
    for tf in [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0] {
        let (clean, noisy) = clean_and_noisy(PidSettings {
            derivative_filter_time_constant_s: tf,
            ..PidSettings::DEFAULT
        });
        println!(
            "Tf {tf}: clean {clean:.1}, noisy {noisy:.1}, ratio {:.2}",
            noisy / clean
        );
    }
}
