//! What the driver perceives: the inputs, cleaned of values a master should not send, and delayed by the
//! reaction time in a ring buffer that is allocated once.

use serde::{Deserialize, Serialize};

use crate::io::{DriverInputs, PREVIEW_POINTS};

/// One sample of what the driver sees and feels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Perception {
    /// Desired speed now [m/s], >= 0.
    pub desired_speed_mps: f64,
    /// Desired speed k x `preview_step` ahead [m/s], index k - 1, >= 0.
    pub desired_speed_ahead_mps: [f64; PREVIEW_POINTS],
    /// Measured vehicle speed [m/s].
    pub speed_mps: f64,
    /// Engaged gear; 0 is neutral (during a shift or when stuck).
    pub gear: i32,
    /// Engine speed \[rpm\].
    pub engine_speed_rpm: f64,
}

impl Default for Perception {
    /// A vehicle at rest in neutral, asked to stay at rest.
    fn default() -> Self {
        Self {
            desired_speed_mps: 0.0,
            desired_speed_ahead_mps: [0.0; PREVIEW_POINTS],
            speed_mps: 0.0,
            gear: 0,
            engine_speed_rpm: 0.0,
        }
    }
}

/// `value` if finite, else `fallback`: a NaN from the master must not reach an integrator.
fn finite_or(value: f64, fallback: f64) -> f64 {
    if value.is_finite() {
        value
    } else {
        fallback
    }
}

impl Perception {
    /// Cleans the inputs: a value that is not finite keeps the previous perception; a negative desired speed now
    /// counts as 0; a preview point that is not finite or negative repeats the point before it. So a master that
    /// does not feed the preview can leave its points at a negative start value and the driver simply sees no
    /// change coming.
    pub fn from_inputs(inputs: &DriverInputs, previous: &Perception) -> Self {
        let desired_speed_mps =
            finite_or(inputs.desired_speed_mps, previous.desired_speed_mps).max(0.0);
        let mut desired_speed_ahead_mps = [0.0; PREVIEW_POINTS];
        let mut before_mps = desired_speed_mps;
        for (seen, &given) in desired_speed_ahead_mps
            .iter_mut()
            .zip(inputs.desired_speed_ahead_mps.iter())
        {
            *seen = if given.is_finite() && given >= 0.0 {
                given
            } else {
                before_mps
            };
            before_mps = *seen;
        }
        Self {
            desired_speed_mps,
            desired_speed_ahead_mps,
            speed_mps: finite_or(inputs.speed_mps, previous.speed_mps),
            gear: inputs.gear,
            engine_speed_rpm: finite_or(inputs.engine_speed_rpm, previous.engine_speed_rpm),
        }
    }

    /// Refuses a perception [`Self::from_inputs`] cannot give: a speed or engine speed that is not finite, a
    /// desired speed (now or ahead) that is not finite or below 0. For restored FMU states.
    pub fn check(&self) -> Result<(), String> {
        let desired_ok = |v: f64| v.is_finite() && v >= 0.0;
        if !desired_ok(self.desired_speed_mps)
            || !self.desired_speed_ahead_mps.iter().all(|&v| desired_ok(v))
            || !self.speed_mps.is_finite()
            || !self.engine_speed_rpm.is_finite()
        {
            return Err(format!(
                "the state's perception (speed {} m/s, engine speed {} rpm, desired {} m/s, ahead {:?}) holds \
                 a value that is not finite or a negative desired speed",
                self.speed_mps,
                self.engine_speed_rpm,
                self.desired_speed_mps,
                self.desired_speed_ahead_mps
            ));
        }
        Ok(())
    }

    /// The desired speed `ahead_s` after this perception's instant [m/s], linearly interpolated between the
    /// preview points (`preview_step_s` apart, the parameter `preview_step`); beyond the last point the last point is held.
    pub fn desired_speed_ahead(&self, ahead_s: f64, preview_step_s: f64) -> f64 {
        let position = (ahead_s.max(0.0) / preview_step_s).min(PREVIEW_POINTS as f64);
        // Point 0 is the desired speed now, point k (1..=PREVIEW_POINTS) is desired_speed_ahead_mps[k - 1].
        let point = |k: usize| {
            if k == 0 {
                self.desired_speed_mps
            } else {
                self.desired_speed_ahead_mps[k - 1]
            }
        };
        let below = (position.floor() as usize).min(PREVIEW_POINTS);
        if below == PREVIEW_POINTS {
            return point(PREVIEW_POINTS);
        }
        let fraction = position - below as f64;
        point(below) + fraction * (point(below + 1) - point(below))
    }
}

/// Whole samples that make up at least `delay_s` (rounded up, so the delay is never shorter than configured;
/// exact when the delay is a multiple of the sample time, as the defaults are).
pub fn delay_samples(delay_s: f64, sample_time_s: f64) -> usize {
    // The small margin keeps 0.16 / 0.02 = 8.000000000000002 at 8 samples.
    (delay_s / sample_time_s - 1e-9).ceil().max(0.0) as usize
}

/// The reaction-time delay: a ring buffer of perceptions, sized once at construction.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PerceptionDelay {
    /// `delay + 1` perceptions; `next` is where the newest goes, and after it the oldest sits.
    buffer: Vec<Perception>,
    next: usize,
    primed: bool,
}

impl PerceptionDelay {
    /// A delay of `delay_samples` driver samples (0: the driver perceives the inputs of the same sample).
    pub fn new(delay_samples: usize) -> Self {
        Self {
            buffer: vec![Perception::default(); delay_samples + 1],
            next: 0,
            primed: false,
        }
    }

    /// Takes the buffer of `saved` (an FMU state's delay, of a driver built alike); refuses one of another
    /// length or with a perception that cleaned inputs cannot give (see [`Perception::check`]).
    pub fn restore(&mut self, saved: &PerceptionDelay) -> Result<(), String> {
        if saved.buffer.len() != self.buffer.len() || saved.next >= saved.buffer.len() {
            return Err(format!(
                "the state's reaction delay holds {} samples (next {}), this driver's {}",
                saved.buffer.len(),
                saved.next,
                self.buffer.len()
            ));
        }
        for perception in &saved.buffer {
            perception.check()?;
        }
        self.buffer.copy_from_slice(&saved.buffer);
        self.next = saved.next;
        self.primed = saved.primed;
        Ok(())
    }

    /// The delay in samples.
    pub fn delay_samples(&self) -> usize {
        self.buffer.len() - 1
    }

    /// Forgets the past (the next `push` primes the buffer again); keeps the allocation.
    pub fn reset(&mut self) {
        self.next = 0;
        self.primed = false;
    }

    /// Stores the newest perception and returns the one `delay_samples` old. The first call fills the buffer with
    /// it: the driver has been looking at the same scene for as long as its reaction time before the start.
    pub fn push(&mut self, newest: Perception) -> Perception {
        if !self.primed {
            self.buffer.fill(newest);
            self.primed = true;
        }
        self.buffer[self.next] = newest;
        self.next = (self.next + 1) % self.buffer.len();
        // After the write, `next` points at the oldest entry: written delay_samples pushes ago.
        self.buffer[self.next]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(desired_mps: f64, speed_mps: f64) -> DriverInputs {
        DriverInputs {
            desired_speed_mps: desired_mps,
            desired_speed_ahead_mps: [desired_mps; PREVIEW_POINTS],
            speed_mps,
            gear: 1,
            engine_speed_rpm: 1000.0,
        }
    }

    #[test]
    fn delay_returns_the_sample_pushed_that_many_samples_ago() {
        let mut delay = PerceptionDelay::new(3);
        let seen: Vec<f64> = (0..8)
            .map(|k| {
                delay
                    .push(Perception::from_inputs(
                        &inputs(0.0, k as f64),
                        &Perception::default(),
                    ))
                    .speed_mps
            })
            .collect();
        assert_eq!(seen, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn zero_delay_perceives_the_present() {
        let mut delay = PerceptionDelay::new(0);
        let now = Perception::from_inputs(&inputs(3.0, 2.0), &Perception::default());
        assert_eq!(delay.push(now), now);
    }

    #[test]
    fn delay_samples_round_up_but_keep_exact_multiples() {
        assert_eq!(delay_samples(0.16, 0.02), 8);
        assert_eq!(delay_samples(0.17, 0.02), 9);
        assert_eq!(delay_samples(0.0, 0.02), 0);
    }

    #[test]
    fn preview_is_interpolated_and_held_past_its_end() {
        let mut given = inputs(10.0, 0.0);
        for (k, point) in given.desired_speed_ahead_mps.iter_mut().enumerate() {
            *point = 10.0 + (k + 1) as f64;
        }
        let seen = Perception::from_inputs(&given, &Perception::default());
        assert!((seen.desired_speed_ahead(0.25, 0.5) - 10.5).abs() < 1e-12);
        assert!((seen.desired_speed_ahead(1.0, 0.5) - 12.0).abs() < 1e-12);
        assert!((seen.desired_speed_ahead(9.0, 0.5) - 20.0).abs() < 1e-12);
    }

    #[test]
    fn preview_points_not_fed_repeat_the_point_before() {
        let mut given = inputs(10.0, 0.0);
        given.desired_speed_ahead_mps[0] = 12.0;
        given.desired_speed_ahead_mps[1..].fill(-1.0);
        given.desired_speed_ahead_mps[5] = f64::NAN;
        let seen = Perception::from_inputs(&given, &Perception::default());
        assert!(seen.desired_speed_ahead_mps.iter().all(|&v| v == 12.0));
    }

    #[test]
    fn non_finite_measurements_keep_the_previous_perception() {
        let previous = Perception::from_inputs(&inputs(5.0, 4.0), &Perception::default());
        let seen = Perception::from_inputs(&inputs(f64::NAN, f64::INFINITY), &previous);
        assert_eq!(seen.desired_speed_mps, 5.0);
        assert_eq!(seen.speed_mps, 4.0);
    }
}
