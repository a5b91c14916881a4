//! The reference shaping every controller reads the desired speed through: what a person makes of a trace.
//!
//! - A ramp of the desired speed no steeper than `ramp_follow_limit` (every real drive cycle's, recorded at 1 Hz)
//!   is followed as given: the driver is following a trace.
//! - A steeper change (a step, as on a test bench or from a speed-limit sign) is followed at the comfort
//!   limits, speed-dependent as VECTO's driver model for trucks (`docs/driver.md`), not at whatever the
//!   controller could get out of the vehicle.
//! - Such a change is seen no earlier than the controller's lead plus [`ANTICIPATION_S`] before it comes: a
//!   person does not set off for a rise, nor brake for a drop, seconds before the trace asks for it. Ramps the
//!   trace asks for stay visible over the whole preview (the MPC plans with them).
//!
//! The shaped desired speed now is the one state; the shaped preview is recomputed from it every sample.

use serde::{Deserialize, Serialize};

use crate::io::PREVIEW_POINTS;
use crate::perception::Perception;
use crate::CommonSettings;

/// How much earlier than its lead a controller may see a step coming \[s\]: the drive-quality band's time
/// tolerance (a speed within 2 km/h of the desired speed 1 s earlier or later counts as on the trace).
pub const ANTICIPATION_S: f64 = 1.0;

/// Speeds \[m/s\] of VECTO's driver acceleration table (0, 25, 50, 60, 120 km/h) and the limits there as
/// fractions of the low-speed limit: acceleration 1/1/0.64/0.5/0.5, deceleration 1/1/1/0.5/0.5
/// (VECTO `Truck.vacc`, `../shared/reference/truck-parameters.md`).
const VECTO_SPEEDS_MPS: [f64; 5] = [0.0, 25.0 / 3.6, 50.0 / 3.6, 60.0 / 3.6, 120.0 / 3.6];
const VECTO_ACCELERATION_SHAPE: [f64; 5] = [1.0, 1.0, 0.64, 0.5, 0.5];
const VECTO_DECELERATION_SHAPE: [f64; 5] = [1.0, 1.0, 1.0, 0.5, 0.5];

/// The shaping's settings (from [`crate::CommonSettings`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapingLimits {
    /// Comfort acceleration up to 25 km/h \[m/s²\] (less above, as VECTO's).
    pub acceleration_mps2: f64,
    /// Comfort deceleration up to 50 km/h \[m/s²\] (less above, as VECTO's), > 0.
    pub deceleration_mps2: f64,
    /// Ramps of the desired speed up to this steep are followed as given \[m/s²\].
    pub ramp_follow_limit_mps2: f64,
    /// How far ahead of the perceived instant a step is seen \[s\]: reaction time + lead + [`ANTICIPATION_S`].
    pub visible_ahead_s: f64,
    /// Spacing of the preview points \[s\].
    pub preview_step_s: f64,
    /// The driver's sample time \[s\].
    pub sample_time_s: f64,
}

/// The shaping: its limits and the shaped desired speed at the perceived instant.
#[derive(Debug, Clone)]
pub struct ReferenceShaping {
    limits: ShapingLimits,
    state: ShapingState,
}

/// What a sample changes: the desired speed perceived at the last sample and its shaped value (`None` before
/// the first sample, which takes the desired speed as it is).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ShapingState {
    last: Option<LastSample>,
}

/// The desired speed perceived at the last sample, as given and as shaped \[m/s\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct LastSample {
    given_mps: f64,
    shaped_mps: f64,
}

fn vecto_shape(shape: &[f64; 5], speed_mps: f64) -> f64 {
    let v = speed_mps.max(0.0);
    for i in 0..VECTO_SPEEDS_MPS.len() - 1 {
        let (v0, v1) = (VECTO_SPEEDS_MPS[i], VECTO_SPEEDS_MPS[i + 1]);
        if v <= v1 {
            return shape[i] + (v - v0) / (v1 - v0) * (shape[i + 1] - shape[i]);
        }
    }
    shape[shape.len() - 1]
}

impl ShapingLimits {
    /// The limits `common` sets, for a driver that sees a step `visible_ahead_s` ahead of what it perceives.
    pub fn of(common: &CommonSettings, visible_ahead_s: f64) -> Self {
        Self {
            acceleration_mps2: common.comfort_acceleration_mps2,
            deceleration_mps2: common.comfort_deceleration_mps2,
            ramp_follow_limit_mps2: common.ramp_follow_limit_mps2,
            visible_ahead_s,
            preview_step_s: common.preview_step_s,
            sample_time_s: common.sample_time_s,
        }
    }

    /// Comfort acceleration at this speed \[m/s²\].
    pub fn acceleration_at(&self, speed_mps: f64) -> f64 {
        self.acceleration_mps2 * vecto_shape(&VECTO_ACCELERATION_SHAPE, speed_mps)
    }

    /// Comfort deceleration at this speed \[m/s²\], > 0.
    pub fn deceleration_at(&self, speed_mps: f64) -> f64 {
        self.deceleration_mps2 * vecto_shape(&VECTO_DECELERATION_SHAPE, speed_mps)
    }

    /// The shaped speed `dt_s` after `shaped_mps`, heading for `target_mps`, where the trace itself moves by
    /// `ramp_mps` over that time (0 when that is a step, not a ramp to follow): the ramp is followed, and a gap
    /// left by a step closes at the comfort limit on top of it.
    fn advance(&self, shaped_mps: f64, target_mps: f64, ramp_mps: f64, dt_s: f64) -> f64 {
        let up = self.acceleration_at(shaped_mps) * dt_s + ramp_mps.max(0.0);
        let down = self.deceleration_at(shaped_mps) * dt_s + (-ramp_mps).max(0.0);
        (shaped_mps + (target_mps - shaped_mps).clamp(-down, up)).max(0.0)
    }

    /// The part of the trace's change `change_mps` over `dt_s` that is a ramp to follow as given.
    fn followed_ramp(&self, change_mps: f64, dt_s: f64) -> f64 {
        if change_mps.abs() <= self.ramp_follow_limit_mps2 * dt_s + 1e-12 {
            change_mps
        } else {
            0.0
        }
    }
}

impl ReferenceShaping {
    /// A shaping with these limits, before its first sample.
    pub fn new(limits: ShapingLimits) -> Self {
        Self {
            limits,
            state: ShapingState::default(),
        }
    }

    /// Back to before the first sample.
    pub fn reset(&mut self) {
        self.state = ShapingState::default();
    }

    /// Its state, for an FMU state.
    pub fn snapshot(&self) -> ShapingState {
        self.state
    }

    /// Takes a state from [`Self::snapshot`]; refuses a desired speed that is not finite or is negative.
    pub fn restore(&mut self, state: &ShapingState) -> Result<(), String> {
        if let Some(last) = state.last {
            let ok = |v: f64| v.is_finite() && v >= 0.0;
            if !(ok(last.given_mps) && ok(last.shaped_mps)) {
                return Err(format!(
                    "the state's desired speed {} m/s (shaped {} m/s) is not finite or is negative",
                    last.given_mps, last.shaped_mps
                ));
            }
        }
        self.state = *state;
        Ok(())
    }

    /// `seen` with its desired speed now and ahead shaped (see the module's text); advances the state by one
    /// driver sample.
    pub fn shape(&mut self, seen: &Perception) -> Perception {
        let limits = &self.limits;
        let step_s = limits.preview_step_s;
        let given_now_mps = seen.desired_speed_mps;
        // The present moves on from the last sample by the same rule as the preview's points, exactly: a trace
        // followed as given stays so.
        let start_mps = match self.state.last {
            None => given_now_mps,
            Some(last) => {
                let dt_s = limits.sample_time_s;
                let ramp_mps = limits.followed_ramp(given_now_mps - last.given_mps, dt_s);
                limits.advance(last.shaped_mps, given_now_mps, ramp_mps, dt_s)
            }
        };
        self.state.last = Some(LastSample {
            given_mps: given_now_mps,
            shaped_mps: start_mps,
        });
        let mut shaped = *seen;
        shaped.desired_speed_mps = start_mps;
        // What the driver sees of the trace: every ramp to follow, and the steps up to `visible_ahead_s`. A
        // step between two preview points may come anywhere between them: it is taken at the later one, so
        // that it is never acted on early (and at most one preview step late, until it reaches the present).
        let mut visible_mps = given_now_mps;
        let mut step_at_this_point_mps = 0.0;
        let mut shaped_mps = start_mps;
        let mut before_mps = given_now_mps;
        for k in 0..PREVIEW_POINTS {
            let given_mps = seen.desired_speed_ahead_mps[k];
            let change_mps = given_mps - before_mps;
            let ramp_mps = limits.followed_ramp(change_mps, step_s);
            visible_mps += ramp_mps + step_at_this_point_mps;
            let step_mps = change_mps - ramp_mps;
            let in_sight = (k + 1) as f64 * step_s <= limits.visible_ahead_s + 1e-9;
            step_at_this_point_mps = if in_sight { step_mps } else { 0.0 };
            shaped_mps = limits.advance(shaped_mps, visible_mps.max(0.0), ramp_mps, step_s);
            shaped.desired_speed_ahead_mps[k] = shaped_mps;
            before_mps = given_mps;
        }
        shaped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> ShapingLimits {
        ShapingLimits {
            acceleration_mps2: 1.0,
            deceleration_mps2: 1.0,
            ramp_follow_limit_mps2: 3.0,
            visible_ahead_s: 1.66,
            preview_step_s: 0.5,
            sample_time_s: 0.02,
        }
    }

    fn preview(now: f64, ahead: impl Fn(f64) -> f64) -> Perception {
        let mut p = Perception {
            desired_speed_mps: now,
            ..Perception::default()
        };
        for k in 0..PREVIEW_POINTS {
            p.desired_speed_ahead_mps[k] = ahead((k + 1) as f64 * 0.5);
        }
        p
    }

    #[test]
    fn a_ramp_of_a_cycle_is_followed_as_given() {
        let mut shaping = ReferenceShaping::new(limits());
        let seen = preview(5.0, |t| 5.0 + 2.0 * t);
        let shaped = shaping.shape(&seen);
        assert_eq!(shaped.desired_speed_ahead_mps, seen.desired_speed_ahead_mps);
        let next = shaping.shape(&preview(5.04, |t| 5.04 + 2.0 * t));
        assert!((next.desired_speed_mps - 5.04).abs() < 1e-12, "{next:?}");
    }

    #[test]
    fn a_step_is_followed_at_the_comfort_limit_from_when_it_comes() {
        let mut shaping = ReferenceShaping::new(limits());
        // A step from 0 to 13.9 m/s between 0.5 and 1.0 s ahead: taken at 1.0 s, seen (within 1.66 s), ramped
        // at 1 m/s² from there.
        let shaped = shaping.shape(&preview(0.0, |t| if t >= 1.0 { 13.9 } else { 0.0 }));
        assert_eq!(shaped.desired_speed_ahead_mps[..2], [0.0, 0.0]);
        assert!(
            (shaped.desired_speed_ahead_mps[2] - 0.5).abs() < 1e-9,
            "{:?}",
            shaped
        );
        assert!((shaped.desired_speed_ahead_mps[4] - 1.5).abs() < 1e-9);
        assert_eq!(shaped.desired_speed_mps, 0.0);
    }

    #[test]
    fn a_step_beyond_the_lead_and_the_tolerance_is_not_seen_yet() {
        let mut shaping = ReferenceShaping::new(limits());
        // Between 1.5 and 2.0 s: taken at 2.0 s, beyond 1.66 s.
        let shaped = shaping.shape(&preview(0.0, |t| if t >= 2.0 { 13.9 } else { 0.0 }));
        assert!(
            shaped.desired_speed_ahead_mps.iter().all(|&v| v == 0.0),
            "{shaped:?}"
        );
    }

    #[test]
    fn a_step_with_no_preview_ramps_from_the_present_and_the_state_carries_it() {
        let mut shaping = ReferenceShaping::new(limits());
        shaping.shape(&preview(0.0, |_| 0.0));
        let mut now = 0.0;
        for _ in 0..50 {
            let shaped = shaping.shape(&preview(13.9, |_| 13.9));
            assert!(shaped.desired_speed_mps > now);
            now = shaped.desired_speed_mps;
        }
        // 50 samples of 20 ms at 1 m/s².
        assert!((now - 1.0).abs() < 1e-9, "{now}");
    }

    #[test]
    fn a_drop_is_followed_at_the_comfort_deceleration_and_the_limits_fall_with_speed() {
        let l = limits();
        assert_eq!(l.acceleration_at(0.0), 1.0);
        assert!((l.acceleration_at(50.0 / 3.6) - 0.64).abs() < 1e-12);
        assert_eq!(l.deceleration_at(50.0 / 3.6), 1.0);
        assert_eq!(l.deceleration_at(80.0 / 3.6), 0.5);
        let mut shaping = ReferenceShaping::new(l);
        shaping.shape(&preview(10.0, |_| 10.0));
        let shaped = shaping.shape(&preview(10.0, |t| if t >= 0.5 { 0.0 } else { 10.0 }));
        assert_eq!(shaped.desired_speed_ahead_mps[0], 10.0);
        assert!(
            (shaped.desired_speed_ahead_mps[1] - 9.5).abs() < 1e-9,
            "{shaped:?}"
        );
    }

    #[test]
    fn a_state_that_no_sample_gives_is_refused_and_changes_nothing() {
        let mut shaping = ReferenceShaping::new(limits());
        shaping.shape(&preview(3.0, |_| 3.0));
        let before = shaping.snapshot();
        for bad in [f64::NAN, -1.0, f64::INFINITY] {
            let state = ShapingState {
                last: Some(LastSample {
                    given_mps: 3.0,
                    shaped_mps: bad,
                }),
            };
            assert!(shaping.restore(&state).is_err());
            assert_eq!(shaping.snapshot(), before);
        }
    }
}
