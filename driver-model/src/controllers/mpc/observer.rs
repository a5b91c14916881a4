//! The MPC's observer: a Kalman filter on the prediction model from the measured speed, with an integrating
//! input disturbance so that grade, mass and model error leave no steady-state offset, and an integrating
//! error of the gas's gain so that another engine or load is learnt rather than fought.
//!
//! The state is `z = (x, w, θ)`: the model's state, the disturbance `w` [% brake], which enters where the
//! brake (and the grade) does, and the gas gain's relative error `θ`, which scales the gas column
//! (`b_gas (1 + θ)`); both follow random walks. With the inputs known the model is linear in `z` (the column
//! of `θ` is `b_gas` times the gas input), so the filter is the plain linear one. Process noise: a white
//! input error of `input_noise_pct` per model sample through the brake column (fast model error), the random
//! walks' `disturbance_noise_pct` and `gain_noise` per square-root second; the measurement: the speed with
//! `speed_noise_mps`.
//!
//! Standing still is the model's floor, not linear behaviour: while the measured speed is below
//! [`STANDSTILL_MPS`] the filter sets the state to the measured speed and leaves the disturbances and the
//! covariance alone (a held brake would otherwise read as a disturbance pushing forward, and a long stop would
//! inflate the disturbances' variances). Near a standstill (the measured and the predicted speed below
//! [`NEAR_STANDSTILL_MPS`]) the truck is not the linear model either (the brakes hold it, the launch clutch
//! slips, the floor clips): a measurement then corrects the speed only, so a noisy speedometer at a stop
//! teaches the filter nothing.
//!
//! A measurement equal to the last model sample's while moving carries no news (a master that updates the
//! speed more slowly than the model samples, or a frozen signal): the filter predicts without it, and takes
//! the first new value as it is.
//!
//! A measurement whose innovation is implausible (beyond [`OUTLIER_SIGMAS`] standard deviations and
//! [`OUTLIER_MIN_MPS`]) is not used: a frozen or jumping speed signal would otherwise be learnt as a
//! disturbance. After [`OUTLIER_RESYNC_S`] of such measurements in a row the filter believes the sensor again
//! and sets its speed to the measurement, forgetting the disturbance it may have learnt from the bad signal.

use serde::{Deserialize, Serialize};

use super::model::PredictionModel;

/// Below this measured speed [m/s] the truck counts as standing.
pub const STANDSTILL_MPS: f64 = 0.1;

/// Below this measured and predicted speed \[m/s\] a measurement corrects the speed only.
pub const NEAR_STANDSTILL_MPS: f64 = 0.5;

/// An innovation beyond this many of its standard deviations is an outlier.
pub const OUTLIER_SIGMAS: f64 = 5.0;
/// ... and beyond this \[m/s\] (a lower bound for a filter that has become very sure).
pub const OUTLIER_MIN_MPS: f64 = 0.5;
/// After outliers for this long \[s\] the filter resynchronises on the measurement.
pub const OUTLIER_RESYNC_S: f64 = 3.0;

/// Initial standard deviation of the disturbance [% brake]: a grade of about 5 % (196 % brake per unit grade).
const INITIAL_DISTURBANCE_STD_PCT: f64 = 10.0;
/// Initial standard deviation of the gas gain's relative error [-]: the engine and load may differ a lot from
/// the truck the model was identified on (the 16 L engine pulls 2.2 times the 9 L's torque).
const INITIAL_GAIN_STD: f64 = 0.5;
/// Initial standard deviation of each state [model units, m/s for the speed].
const INITIAL_STATE_STD: f64 = 0.1;
/// The gas gain's relative error is kept within these bounds [-]: the gas always pulls.
const GAIN_ERROR_RANGE: (f64, f64) = (-0.8, 5.0);

/// How noisy the model and the measurement are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverNoise {
    /// Measurement error of the speed, standard deviation \[m/s\].
    pub speed_noise_mps: f64,
    /// White model error per model sample, as brake pedal, standard deviation [%].
    pub input_noise_pct: f64,
    /// Random walk of the disturbance, standard deviation per square-root second [%].
    pub disturbance_noise_pct: f64,
    /// Random walk of the gas gain's relative error, standard deviation per square-root second [-].
    pub gain_noise: f64,
}

/// The Kalman filter; every buffer is allocated at construction.
#[derive(Debug, Clone)]
pub struct Observer {
    n: usize,
    /// z = (x, w, θ).
    z: Vec<f64>,
    /// Covariance of z, row-major nz x nz with nz = n + 2.
    p: Vec<f64>,
    /// Scratch: the next state, F, F P, the output row, P h.
    x_next: Vec<f64>,
    f: Vec<f64>,
    fp: Vec<f64>,
    h: Vec<f64>,
    ph: Vec<f64>,
    input_variance: f64,
    disturbance_variance_per_step: f64,
    gain_variance_per_step: f64,
    speed_variance: f64,
    /// The measurement of the last model sample (NaN: none), and whether the ones since were stale.
    last_measurement: Option<f64>,
    stale: bool,
    /// Outliers in a row, and how many make the filter resynchronise.
    outliers: usize,
    resync_after: usize,
}

/// The filter's dynamic state (an FMU state's part): the estimate, its covariance and the outlier logic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObserverState {
    z: Vec<f64>,
    p: Vec<f64>,
    last_measurement: Option<f64>,
    stale: bool,
    outliers: usize,
}

impl Observer {
    /// The dynamic state, to restore with [`Self::restore`] into a filter built alike.
    pub fn snapshot(&self) -> ObserverState {
        ObserverState {
            z: self.z.clone(),
            p: self.p.clone(),
            last_measurement: self.last_measurement,
            stale: self.stale,
            outliers: self.outliers,
        }
    }

    /// Takes a state from [`Self::snapshot`] of a filter built alike; refuses one of another size or with
    /// values that are not finite, and then changes nothing.
    pub fn restore(&mut self, state: &ObserverState) -> Result<(), String> {
        if state.z.len() != self.z.len() || state.p.len() != self.p.len() {
            return Err(format!(
                "the observer state has {} + {} values, this filter {} + {}",
                state.z.len(),
                state.p.len(),
                self.z.len(),
                self.p.len()
            ));
        }
        if !state.z.iter().chain(&state.p).all(|v| v.is_finite())
            || state.last_measurement.is_some_and(|v| !v.is_finite())
        {
            return Err("the observer state holds a value that is not finite".to_string());
        }
        self.z.copy_from_slice(&state.z);
        self.p.copy_from_slice(&state.p);
        self.last_measurement = state.last_measurement;
        self.stale = state.stale;
        self.outliers = state.outliers;
        Ok(())
    }
    /// A filter for `model` at rest (its rest state), with `noise`.
    pub fn new(model: &PredictionModel, noise: ObserverNoise) -> Self {
        let n = model.state_count();
        let nz = n + 2;
        let mut observer = Self {
            n,
            z: vec![0.0; nz],
            p: vec![0.0; nz * nz],
            x_next: vec![0.0; n],
            f: vec![0.0; nz * nz],
            fp: vec![0.0; nz * nz],
            h: vec![0.0; nz],
            ph: vec![0.0; nz],
            input_variance: noise.input_noise_pct.powi(2),
            disturbance_variance_per_step: noise.disturbance_noise_pct.powi(2)
                * model.sample_time_s(),
            gain_variance_per_step: noise.gain_noise.powi(2) * model.sample_time_s(),
            speed_variance: noise.speed_noise_mps.powi(2),
            last_measurement: None,
            stale: false,
            outliers: 0,
            resync_after: (OUTLIER_RESYNC_S / model.sample_time_s()).ceil() as usize,
        };
        observer.reset(model, model.lowest_gear(), 0.0);
        observer
    }

    fn nz(&self) -> usize {
        self.n + 2
    }

    /// Back to the rest state moved to `speed_mps` in `gear`, no disturbance, the model's gain, the initial
    /// covariance.
    pub fn reset(&mut self, model: &PredictionModel, gear: u8, speed_mps: f64) {
        let n = self.n;
        let nz = self.nz();
        self.z[..n].copy_from_slice(model.initial_state());
        self.z[n] = 0.0;
        self.z[n + 1] = 0.0;
        model.set_speed(&mut self.z[..n], gear, speed_mps.max(0.0));
        self.p.fill(0.0);
        for i in 0..n {
            self.p[i * nz + i] = INITIAL_STATE_STD.powi(2);
        }
        self.p[n * nz + n] = INITIAL_DISTURBANCE_STD_PCT.powi(2);
        self.p[(n + 1) * nz + n + 1] = INITIAL_GAIN_STD.powi(2);
        self.outliers = 0;
        self.last_measurement = None;
        self.stale = false;
    }

    /// Measurements rejected as outliers in a row.
    pub fn outliers_in_a_row(&self) -> usize {
        self.outliers
    }

    /// The model state x.
    pub fn state(&self) -> &[f64] {
        &self.z[..self.n]
    }

    /// The disturbance w [% brake]: positive pulls back like braking (uphill).
    pub fn disturbance_pct(&self) -> f64 {
        self.z[self.n]
    }

    /// The factor on the model's gas column, 1 + θ.
    pub fn gas_gain(&self) -> f64 {
        1.0 + self.z[self.n + 1]
    }

    /// The disturbance's variance [%²].
    pub fn disturbance_variance(&self) -> f64 {
        let nz = self.nz();
        self.p[self.n * nz + self.n]
    }

    /// One model sample in `gear`: the time update with the average inputs, then the measurement update when
    /// there is a measurement (`Some((gear, speed))` at the sample's end). Standing still (a measured speed
    /// below [`STANDSTILL_MPS`]) only sets the state to the measured speed.
    pub fn step(
        &mut self,
        model: &PredictionModel,
        gear: u8,
        gas_in: f64,
        brake_pct: f64,
        measured: Option<(u8, f64)>,
    ) {
        let last = self
            .last_measurement
            .replace(measured.map_or(f64::NAN, |(_, v)| v));
        match measured {
            Some((gear, speed_mps)) if speed_mps < STANDSTILL_MPS => {
                let n = self.n;
                model.set_speed(&mut self.z[..n], gear, speed_mps.max(0.0));
            }
            // The very value of the last model sample while moving is no news (a master that updates the speed
            // more slowly, or a frozen signal): predict without it.
            Some((_, speed_mps)) if last == Some(speed_mps) && speed_mps >= NEAR_STANDSTILL_MPS => {
                self.stale = true;
                self.predict(model, gear, gas_in, brake_pct);
            }
            Some((measured_gear, speed_mps)) => {
                self.predict(model, gear, gas_in, brake_pct);
                self.update(model, measured_gear, speed_mps);
                self.stale = false;
            }
            None => self.predict(model, gear, gas_in, brake_pct),
        }
    }

    /// Time update over one model sample in `gear` with the average inputs: `gas_in` with the gear factor and
    /// the gas offset (the gain is applied here), `brake_pct` the brake pedal (the disturbance is added here).
    pub fn predict(&mut self, model: &PredictionModel, gear: u8, gas_in: f64, brake_pct: f64) {
        let n = self.n;
        let nz = self.nz();
        let w = self.z[n];
        let gain = self.gas_gain();
        let speed_mps = model.output(&self.z[..n], gear, true).max(0.0);
        model.step(
            &self.z[..n],
            &mut self.x_next,
            gain * gas_in,
            brake_pct + w,
            true,
        );
        model.add_speed_squared(&self.z[..n], &mut self.x_next, gear, speed_mps, true);
        self.z[..n].copy_from_slice(&self.x_next);
        model.apply_floor(&mut self.z[..n]);

        // F = [[A + drag Jacobian, b_brake, b_gas gas_in], [0, 1, 0], [0, 0, 1]].
        self.f.fill(0.0);
        let a = model.a();
        for i in 0..n {
            self.f[i * nz..i * nz + n].copy_from_slice(&a[i * n..(i + 1) * n]);
        }
        // The Jacobian of the drag is n x n: add it through a row-major n x n view of F's state block.
        for i in 0..n {
            for j in 0..n {
                self.fp[i * n + j] = 0.0;
            }
        }
        model.add_speed_squared_jacobian(&mut self.fp[..n * n], gear, speed_mps);
        for i in 0..n {
            for j in 0..n {
                self.f[i * nz + j] += self.fp[i * n + j];
            }
            self.f[i * nz + n] = model.brake_column()[i];
            self.f[i * nz + n + 1] = model.gas_column()[i] * gas_in;
        }
        self.f[n * nz + n] = 1.0;
        self.f[(n + 1) * nz + n + 1] = 1.0;

        // P = F P F' + Q.
        for i in 0..nz {
            for j in 0..nz {
                self.fp[i * nz + j] = (0..nz)
                    .map(|l| self.f[i * nz + l] * self.p[l * nz + j])
                    .sum();
            }
        }
        for i in 0..nz {
            for j in 0..nz {
                self.p[i * nz + j] = (0..nz)
                    .map(|l| self.fp[i * nz + l] * self.f[j * nz + l])
                    .sum();
            }
        }
        let bb = model.brake_column();
        for i in 0..n {
            for j in 0..n {
                self.p[i * nz + j] += self.input_variance * bb[i] * bb[j];
            }
        }
        self.p[n * nz + n] += self.disturbance_variance_per_step;
        self.p[(n + 1) * nz + n + 1] += self.gain_variance_per_step;
    }

    /// Measurement update with the speed `speed_mps` measured in `gear`.
    pub fn update(&mut self, model: &PredictionModel, gear: u8, speed_mps: f64) {
        let n = self.n;
        let nz = self.nz();
        model.output_row(gear, &mut self.h[..n]);
        self.h[n] = 0.0;
        self.h[n + 1] = 0.0;
        let mut innovation_variance = self.speed_variance;
        for i in 0..nz {
            self.ph[i] = (0..nz).map(|j| self.p[i * nz + j] * self.h[j]).sum();
            innovation_variance += self.h[i] * self.ph[i];
        }
        let innovation = speed_mps - model.output(&self.z[..n], gear, true);
        let gate = (OUTLIER_SIGMAS * innovation_variance.sqrt()).max(OUTLIER_MIN_MPS);
        // The first news after a stale spell is taken as it is: the prediction has run open loop meanwhile.
        if innovation.abs() > gate && !self.stale {
            self.outliers += 1;
            if self.outliers >= self.resync_after {
                // The sensor is believed again; what the filter learnt meanwhile is not (the gain, learnt over
                // many accelerations, is kept).
                self.outliers = 0;
                model.set_speed(&mut self.z[..n], gear, speed_mps.max(0.0));
                self.z[n] = 0.0;
                for i in 0..nz {
                    self.p[i * nz + n] = 0.0;
                    self.p[n * nz + i] = 0.0;
                }
                self.p[n * nz + n] = INITIAL_DISTURBANCE_STD_PCT.powi(2);
            }
            return;
        }
        self.outliers = 0;
        let predicted_mps = model.output(&self.z[..n], gear, true);
        if speed_mps < NEAR_STANDSTILL_MPS && predicted_mps < NEAR_STANDSTILL_MPS {
            model.set_speed(&mut self.z[..n], gear, speed_mps.max(0.0));
            return;
        }
        for i in 0..nz {
            self.z[i] += self.ph[i] / innovation_variance * innovation;
        }
        self.z[n + 1] = self.z[n + 1].clamp(GAIN_ERROR_RANGE.0, GAIN_ERROR_RANGE.1);
        // P = P - P h h' P / s, then symmetric against rounding.
        for i in 0..nz {
            for j in 0..nz {
                self.p[i * nz + j] -= self.ph[i] * self.ph[j] / innovation_variance;
            }
        }
        for i in 0..nz {
            for j in (i + 1)..nz {
                let mean = 0.5 * (self.p[i * nz + j] + self.p[j * nz + i]);
                self.p[i * nz + j] = mean;
                self.p[j * nz + i] = mean;
            }
        }
        model.apply_floor(&mut self.z[..n]);
    }

    /// A gear change under GearScaling::OutputContinuous: the state is rescaled (speed continuous), its
    /// covariance with it.
    pub fn rescale_for_gear_change(&mut self, model: &PredictionModel, old_gear: u8, new_gear: u8) {
        let n = self.n;
        let nz = self.nz();
        let scale = model.output_scale(old_gear) / model.output_scale(new_gear);
        model.rescale_for_gear_change(&mut self.z[..n], old_gear, new_gear, true);
        for i in 0..nz {
            for j in 0..nz {
                let factor = if i < n { scale } else { 1.0 } * if j < n { scale } else { 1.0 };
                self.p[i * nz + j] *= factor;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpc::model::tests::integrator_model;
    use crate::mpc::model::GearPhase;

    const NOISE: ObserverNoise = ObserverNoise {
        speed_noise_mps: 0.05,
        input_noise_pct: 1.0,
        disturbance_noise_pct: 3.0,
        gain_noise: 0.0,
    };

    #[test]
    fn observer_converges_on_a_constant_disturbance() {
        // The "truck" is the model itself with a constant pull of 12 % brake (a 6 % grade) that the observer
        // is not told about; 50 % gas in 2nd gear does not quite hold 10 m/s against it (a speed that never
        // changes would be a stale signal). The gain is known: at a constant gas a gain error and a
        // disturbance look alike.
        let model = PredictionModel::new(&integrator_model());
        let phase = GearPhase {
            gear: 2,
            traction: true,
        };
        let mut truck = vec![10.0];
        let mut next = vec![0.0];
        let mut observer = Observer::new(&model, NOISE);
        observer.reset(&model, phase.gear, 10.0);
        // A known gain: this test is about the additive disturbance.
        let nz = observer.nz();
        observer.p[2 * nz + 2] = 0.0;
        let true_disturbance_pct = 12.0;
        let gas_pct = 50.0;
        let gas_in = model.gas_factor(phase) * gas_pct;
        for _ in 0..600 {
            model.step(&truck, &mut next, gas_in, true_disturbance_pct, true);
            truck.copy_from_slice(&next);
            let measured = model.output(&truck, phase.gear, true);
            observer.step(
                &model,
                phase.gear,
                gas_in,
                0.0,
                Some((phase.gear, measured)),
            );
        }
        assert!(
            (observer.disturbance_pct() - true_disturbance_pct).abs() < 0.05,
            "estimated {} %",
            observer.disturbance_pct()
        );
        let speed = model.output(observer.state(), phase.gear, true);
        assert!((speed - model.output(&truck, phase.gear, true)).abs() < 1e-3);
    }

    #[test]
    fn observer_learns_a_stronger_engine_from_a_varying_gas() {
        // The truck's gas pulls 2.2 times harder than the model's (the 16 L engine on a 9 L model); the gas
        // alternates so that the gain can be told from a disturbance.
        let model = PredictionModel::new(&integrator_model());
        let phase = GearPhase {
            gear: 2,
            traction: true,
        };
        let mut truck = vec![10.0];
        let mut next = vec![0.0];
        let mut observer = Observer::new(
            &model,
            ObserverNoise {
                gain_noise: 0.05,
                ..NOISE
            },
        );
        observer.reset(&model, phase.gear, 10.0);
        for k in 0..2400 {
            let gas_pct = if (k / 50) % 2 == 0 { 20.0 } else { 5.0 };
            let gas_in = model.gas_factor(phase) * gas_pct;
            model.step(&truck, &mut next, 2.2 * gas_in, 5.0, true);
            truck.copy_from_slice(&next);
            let measured = model.output(&truck, phase.gear, true);
            observer.step(
                &model,
                phase.gear,
                gas_in,
                0.0,
                Some((phase.gear, measured)),
            );
        }
        assert!(
            (observer.gas_gain() - 2.2).abs() < 0.1,
            "{}",
            observer.gas_gain()
        );
        assert!((observer.disturbance_pct() - 5.0).abs() < 0.5);
    }

    #[test]
    fn a_noisy_speed_at_a_standstill_teaches_nothing() {
        let model = PredictionModel::new(&integrator_model());
        let mut observer = Observer::new(&model, NOISE);
        let before = observer.disturbance_pct();
        let mut noise = crate::mpc::tests::Noise::new(3);
        for _ in 0..600 {
            // The brake holds the truck; the speedometer wobbles around 0 with 0.1 m/s.
            let measured = (0.1 * noise.gaussian()).abs();
            observer.step(&model, 2, 0.0, 30.0, Some((2, measured)));
        }
        assert_eq!(observer.disturbance_pct(), before);
    }

    #[test]
    fn a_frozen_speed_is_not_learnt_and_the_filter_resynchronises() {
        let model = PredictionModel::new(&integrator_model());
        let mut observer = Observer::new(&model, NOISE);
        observer.reset(&model, 2, 20.0);
        let mut truck = vec![20.0];
        let mut next = vec![0.0];
        for k in 0..100 {
            // Braking at 30 %: 1.5 m/s per second; the speed signal freezes at 2 s for 2 s.
            model.step(&truck, &mut next, 0.0, 30.0, true);
            truck.copy_from_slice(&next);
            let actual = model.output(&truck, 2, true);
            let measured = if (20..40).contains(&k) { 17.0 } else { actual };
            observer.step(&model, 2, 0.0, 30.0, Some((2, measured)));
        }
        assert!(
            observer.disturbance_pct().abs() < 1.0,
            "{}",
            observer.disturbance_pct()
        );
        let speed = model.output(observer.state(), 2, true);
        assert!((speed - model.output(&truck, 2, true)).abs() < 0.05);
    }

    #[test]
    fn standing_still_leaves_the_disturbance_alone() {
        let model = PredictionModel::new(&integrator_model());
        let mut observer = Observer::new(&model, NOISE);
        let before = (observer.disturbance_pct(), observer.disturbance_variance());
        for _ in 0..100 {
            // A held brake: the model would go backwards, the truck stands.
            observer.step(&model, 2, 0.0, 30.0, Some((2, 0.0)));
        }
        assert_eq!(
            (observer.disturbance_pct(), observer.disturbance_variance()),
            before
        );
        assert_eq!(model.output(observer.state(), 2, true), 0.0);
    }
}
