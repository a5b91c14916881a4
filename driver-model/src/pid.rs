//! One pedal's PID controller: thesis eq. 4.1-4.3 with the derivative on the measurement and conditional
//! integration (Algorithm 3).

use serde::{Deserialize, Serialize};

/// A discrete PID whose output is a pedal position [%], saturated to 0-100.
///
/// `u_k = Kp e_k + I_k - Kd (y_k - y_{k-1}) / Ts`, `e_k = r_k - y_k` (thesis eq. 4.2-4.3). The derivative acts on
/// the measurement so a step of the reference gives no kick (thesis 4.1). The gains are per second (the thesis's
/// per-sample `KI` and `KD` divided and multiplied by `Ts`), so they do not change with the sample time.
/// For the brake, feed the negated reference and measurement: the brake acts when the vehicle is too fast.
///
/// The derivative term passes a first-order low-pass of time constant `Tf` (backward Euler:
/// `D_k = D_{k-1} + Ts / (Tf + Ts) (D_raw,k - D_{k-1})`), so that noise on the measured speed, which the
/// difference divides by the sample time, does not reach the pedal at full strength; `Tf = 0` is the
/// unfiltered derivative.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Pid {
    integration_band: f64,
    kp: f64,
    ki: f64,
    kd: f64,
    /// The derivative filter's time constant \[s\] (0: none).
    #[serde(default)]
    derivative_filter_time_constant_s: f64,
    integral_pct: f64,
    previous_measurement: Option<f64>,
    /// The filtered derivative term [%].
    #[serde(default)]
    derivative_pct: f64,
}

/// What one PID update produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidOutput {
    /// The pedal position, saturated to 0-100 [%].
    pub pedal_pct: f64,
    /// Whether the integral moved this sample.
    pub integrated: bool,
}

impl Pid {
    /// A PID with gains `kp` [% per unit], `ki` [% per unit s], `kd` [% s per unit], integral 0, integrating only
    /// while |error| < `integration_band` (conditional integration's large-error condition), its derivative
    /// unfiltered (see [`Self::with_derivative_filter`]).
    pub fn new(kp: f64, ki: f64, kd: f64, integration_band: f64) -> Self {
        Self {
            integration_band,
            kp,
            ki,
            kd,
            derivative_filter_time_constant_s: 0.0,
            integral_pct: 0.0,
            previous_measurement: None,
            derivative_pct: 0.0,
        }
    }

    /// The same PID with its derivative through a first-order low-pass of `time_constant_s` (>= 0; 0: none).
    pub fn with_derivative_filter(mut self, time_constant_s: f64) -> Self {
        self.derivative_filter_time_constant_s = time_constant_s.max(0.0);
        self
    }

    /// The integral term `I_k` [%].
    pub fn integral_pct(&self) -> f64 {
        self.integral_pct
    }

    /// Forgets the integral (the derivative keeps its history).
    pub fn clear_integral(&mut self) {
        self.integral_pct = 0.0;
    }

    /// Back to the state of `new`.
    pub fn reset(&mut self) {
        self.integral_pct = 0.0;
        self.previous_measurement = None;
        self.derivative_pct = 0.0;
    }

    /// Takes the integral and the last measurement of `saved` (an FMU state's), keeping this PID's gains;
    /// refuses values that are not finite, and then changes nothing.
    pub fn restore(&mut self, saved: &Pid) -> Result<(), String> {
        if !saved.integral_pct.is_finite()
            || saved.previous_measurement.is_some_and(|v| !v.is_finite())
            || !saved.derivative_pct.is_finite()
        {
            return Err(format!(
                "the state's PID integral {} %, last measurement {:?} or filtered derivative {} % is not a finite \
                 number",
                saved.integral_pct, saved.previous_measurement, saved.derivative_pct
            ));
        }
        self.integral_pct = saved.integral_pct;
        self.previous_measurement = saved.previous_measurement;
        self.derivative_pct = saved.derivative_pct;
        Ok(())
    }

    /// One sample. `may_integrate` carries Algorithm 3's conditions that the PID cannot see (the pedal is in use,
    /// no shift, the vehicle answers); the PID adds the saturation condition itself: the integral moves only if
    /// the output with the moved integral stays strictly between 0 and 100 % and the error is inside the band.
    /// `output_scale` multiplies the whole PID sum before saturation (gain scheduling; 1 for none).
    pub fn update(
        &mut self,
        reference: f64,
        measurement: f64,
        sample_time_s: f64,
        may_integrate: bool,
        output_scale: f64,
    ) -> PidOutput {
        let error = reference - measurement;
        // On the first sample there is no history: no derivative rather than a kick from an assumed past.
        let previous = self.previous_measurement.unwrap_or(measurement);
        self.previous_measurement = Some(measurement);
        let raw_derivative_pct = -self.kd * (measurement - previous) / sample_time_s;
        let tf = self.derivative_filter_time_constant_s;
        self.derivative_pct = if tf > 0.0 {
            self.derivative_pct
                + sample_time_s / (tf + sample_time_s) * (raw_derivative_pct - self.derivative_pct)
        } else {
            raw_derivative_pct
        };
        let derivative_pct = self.derivative_pct;
        let proportional_pct = self.kp * error;

        let candidate_pct = self.integral_pct + self.ki * sample_time_s * error;
        let candidate_output = output_scale * (proportional_pct + candidate_pct + derivative_pct);
        let integrated = may_integrate
            && error.abs() < self.integration_band
            && candidate_output > 0.0
            && candidate_output < 100.0;
        if integrated {
            // The integral stands for the steady pedal the load needs, so it stays within the pedal's range.
            self.integral_pct =
                candidate_pct.clamp(0.0, 100.0 / output_scale.max(f64::MIN_POSITIVE));
        }
        let pedal_pct = (output_scale * (proportional_pct + self.integral_pct + derivative_pct))
            .clamp(0.0, 100.0);
        PidOutput {
            pedal_pct,
            integrated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ramp of the measurement, then its end: the unfiltered derivative jumps to its full value at once; the
    /// filtered one rises towards it with the time constant (63 % after Tf) and decays the same way.
    #[test]
    fn the_derivative_filter_is_a_first_order_lag_of_the_raw_derivative() {
        let tf = 0.2;
        let mut raw = Pid::new(0.0, 0.0, 10.0, 1.0);
        let mut filtered = Pid::new(0.0, 0.0, 10.0, 1.0).with_derivative_filter(tf);
        // Both at 20 (no derivative), then falling 1 m/s per second: the raw derivative is +10 %.
        for pid in [&mut raw, &mut filtered] {
            pid.update(0.0, 20.0, TS, false, 1.0);
        }
        let samples = (tf / TS).round() as usize;
        let (mut raw_pct, mut filtered_pct) = (0.0, 0.0);
        for k in 1..=samples {
            let y = 20.0 - k as f64 * TS;
            raw_pct = raw.update(0.0, y, TS, false, 1.0).pedal_pct;
            filtered_pct = filtered.update(0.0, y, TS, false, 1.0).pedal_pct;
        }
        assert!((raw_pct - 10.0).abs() < 1e-9, "{raw_pct}");
        // Backward Euler over Tf / Ts = 10 samples: 1 - (Tf / (Tf + Ts))^10 = 61.4 % (63.2 % continuous).
        let expected = 10.0 * (1.0 - (tf / (tf + TS)).powi(samples as i32));
        assert!(
            (filtered_pct - expected).abs() < 1e-9,
            "{filtered_pct} vs {expected}"
        );
        assert!((5.9..6.4).contains(&filtered_pct), "{filtered_pct}");
    }

    const TS: f64 = 0.02;

    #[test]
    fn derivative_on_measurement_gives_no_kick_at_a_reference_step() {
        let mut pid = Pid::new(2.0, 0.0, 50.0, 100.0);
        pid.update(10.0, 10.0, TS, false, 1.0);
        let steady = pid.update(10.0, 10.0, TS, false, 1.0).pedal_pct;
        let after_step = pid.update(12.0, 10.0, TS, false, 1.0).pedal_pct;
        // Only the proportional part answers a reference step: 2 % per unit x 2 units.
        assert!(
            (after_step - steady - 4.0).abs() < 1e-12,
            "step gave {after_step}"
        );
        // The same gain does act on a moving measurement (so the derivative is really there):
        // 2 x 1.999 - 50 x 0.001 / 0.02.
        let moving = pid.update(12.0, 10.001, TS, false, 1.0).pedal_pct;
        assert!(
            (moving - (3.998 - 2.5)).abs() < 1e-9,
            "moving gave {moving}"
        );
    }

    #[test]
    fn integrator_is_frozen_while_saturated() {
        let mut pid = Pid::new(30.0, 5.0, 0.0, 100.0);
        for _ in 0..100 {
            let out = pid.update(10.0, 0.0, TS, true, 1.0);
            assert_eq!(out.pedal_pct, 100.0);
            assert!(!out.integrated);
        }
        assert_eq!(pid.integral_pct(), 0.0);
        for _ in 0..100 {
            pid.update(0.0, 10.0, TS, true, 1.0);
        }
        assert_eq!(pid.integral_pct(), 0.0);
    }

    #[test]
    fn integrator_is_frozen_outside_the_integration_band() {
        let mut pid = Pid::new(10.0, 5.0, 0.0, 0.5);
        assert!(!pid.update(1.0, 0.0, TS, true, 1.0).integrated);
        assert!(pid.update(1.0, 0.6, TS, true, 1.0).integrated);
    }

    #[test]
    fn integrator_moves_when_allowed_and_unsaturated() {
        let mut pid = Pid::new(10.0, 5.0, 0.0, 100.0);
        let out = pid.update(1.0, 0.0, TS, true, 1.0);
        assert!(out.integrated);
        assert!((pid.integral_pct() - 5.0 * TS).abs() < 1e-12);
        pid.update(1.0, 0.0, TS, false, 1.0);
        assert!((pid.integral_pct() - 5.0 * TS).abs() < 1e-12);
    }
}
