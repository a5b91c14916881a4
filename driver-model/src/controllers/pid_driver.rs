//! The thesis's PID driver (ch. 4, Fig. 4.1): a gas PID and a brake PID, the pedal filter, the lock, and the
//! gear stimuli's answer; its request then goes through the shared human limits.

use serde::{Deserialize, Serialize};

use super::{BuildContext, Controller, ControllerSettings, Sample};
use crate::gear_stimuli::GearState;
use crate::human_limits::{Foot, Pedal, PedalRequest};
use crate::parameters::parameter_table;
use crate::pedal_filter::PedalFilter;
use crate::perception::Perception;
use crate::pid::Pid;
use crate::ratio::RatioEstimate;
use crate::{DriverSettings, SettingsError};

/// The PID driver's settings (the MPC's fallback runs with them too).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidSettings {
    /// Scale the gas PID's output by `gas_reference_total_ratio` / the current total ratio, so that its gains
    /// ask for the same traction force in every gear.
    pub gas_gain_scheduling: bool,
    /// Total ratio (gear x final drive) at which the gas gains apply unscaled [-].
    pub gas_reference_total_ratio: f64,
    /// Gas PID proportional gain at the reference ratio [% per m/s].
    pub gas_kp: f64,
    /// Gas PID integral gain at the reference ratio [% per (m/s x s)].
    pub gas_ki: f64,
    /// Gas PID derivative gain on the measured speed at the reference ratio [% per m/s²].
    pub gas_kd: f64,
    /// Brake PID proportional gain [% per m/s].
    pub brake_kp: f64,
    /// Brake PID integral gain [% per (m/s x s)].
    pub brake_ki: f64,
    /// Brake PID derivative gain on the measured speed [% per m/s²].
    pub brake_kd: f64,
    /// The derivative's first-order low-pass time constant, both PIDs \[s\] (0: the raw derivative).
    #[serde(default)]
    pub derivative_filter_time_constant_s: f64,
    /// Pedal filter: low-pass time constant \[s\].
    pub pedal_filter_time_constant_s: f64,
    /// Pedal filter: largest change per driver sample [%].
    pub pedal_filter_max_step_pct: f64,
    /// Lock: a pedal counts as used above this position [%].
    pub lock_threshold_pct: f64,
}

impl PidSettings {
    /// The defaults (`docs/driver.md` gives each one's source).
    pub const DEFAULT: Self = Self {
        gas_gain_scheduling: true,
        gas_reference_total_ratio: 2.64,
        gas_kp: 500.0,
        gas_ki: 40.0,
        gas_kd: 100.0,
        brake_kp: 20.0,
        brake_ki: 2.0,
        brake_kd: 2.0,
        derivative_filter_time_constant_s: 0.05,
        pedal_filter_time_constant_s: 0.15,
        pedal_filter_max_step_pct: 3.0,
        lock_threshold_pct: 7.0,
    };
}

impl Default for PidSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ControllerSettings for PidSettings {}

parameter_table!(
    PidSettings,
    pid,
    [
        boolean(
            gas_gain_scheduling,
            "gas_gain_scheduling",
            104,
            "PID: scale the gas PID by gas_reference_total_ratio / the current total ratio"
        ),
        real(
            gas_reference_total_ratio,
            "gas_reference_total_ratio",
            105,
            1.0,
            200.0,
            "1",
            "PID: total ratio (gear x final drive) at which the gas gains apply unscaled, {range}"
        ),
        real(
            gas_kp,
            "gas_kp",
            106,
            0.0,
            5000.0,
            "%/(m/s)",
            "PID: gas proportional gain at the reference ratio, {range}"
        ),
        real(
            gas_ki,
            "gas_ki",
            107,
            0.0,
            5000.0,
            "%/m",
            "PID: gas integral gain at the reference ratio, {range}"
        ),
        real(
            gas_kd,
            "gas_kd",
            108,
            0.0,
            5000.0,
            "%/(m/s2)",
            "PID: gas derivative gain on the measured speed at the reference ratio, {range}"
        ),
        real(
            brake_kp,
            "brake_kp",
            109,
            0.0,
            5000.0,
            "%/(m/s)",
            "PID: brake proportional gain, {range}"
        ),
        real(
            brake_ki,
            "brake_ki",
            110,
            0.0,
            5000.0,
            "%/m",
            "PID: brake integral gain, {range}"
        ),
        real(
            brake_kd,
            "brake_kd",
            111,
            0.0,
            5000.0,
            "%/(m/s2)",
            "PID: brake derivative gain on the measured speed, {range}"
        ),
        real(
            derivative_filter_time_constant_s,
            "derivative_filter_time_constant",
            153,
            0.0,
            5.0,
            "s",
            "PID: the low-pass time constant on both PIDs' derivative of the measured speed, {range}; 0 = unfiltered"
        ),
        real(
            pedal_filter_time_constant_s,
            "pedal_filter_time_constant",
            113,
            0.0,
            5.0,
            "s",
            "PID: the pedal filter's low-pass time constant, {range}"
        ),
        real(
            pedal_filter_max_step_pct,
            "pedal_filter_max_step",
            114,
            0.01,
            100.0,
            "%",
            "PID: the pedal filter's largest change per driver sample, {range}"
        ),
        real(
            lock_threshold_pct,
            "lock_threshold",
            115,
            0.0,
            50.0,
            "%",
            "PID: a pedal counts as in use above this position, {range}"
        ),
    ]
);

/// Two PIDs, two filters and the lock.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PidDriver {
    gas: Pid,
    brake: Pid,
    gas_filter: PedalFilter,
    brake_filter: PedalFilter,
    lock_threshold_pct: f64,
    /// The pedal the lock gives to its controller; `None` until either controller first asks for its pedal.
    lock: Option<Pedal>,
    /// The gear the driver feels, for gain scheduling; `None` when scheduling is off.
    ratio: Option<RatioEstimate>,
    reference_total_ratio: f64,
    sample_time_s: f64,
    /// The last perceived speed [m/s], for the acceleration the driver feels; `None` before the first sample.
    #[serde(default)]
    previous_speed_mps: Option<f64>,
    /// The perceived acceleration, low-passed over [`FELT_ACCELERATION_TIME_CONSTANT_S`] [m/s²].
    #[serde(default)]
    felt_acceleration_mps2: f64,
    /// How long the driver has been off the gas (at most the lock threshold) while too fast \[s\].
    #[serde(default)]
    coasted_s: f64,
}

/// Within this overspeed [m/s] (the suite's ±2 km/h band) a driver who is off the gas coasts while the truck
/// slows on its own, rather than braking: the road load takes the speed off, and a brake tap there is what no
/// one does at a steady cruise on a flat road (issue 12).
const COAST_OVERSPEED_MPS: f64 = 2.0 / 3.6;

/// Inside the coast band the brake waits until the driver has been off the gas this long \[s\] and the truck
/// still gains speed by more than [`COAST_MAX_ACCELERATION_MPS2`]: just off the gas, the engine's torque takes a
/// moment to fade and the speed creeps on; a downgrade that needs the brake keeps pushing it up (model choice:
/// about a reaction time).
const COAST_WAIT_S: f64 = 1.0;

/// See [`COAST_WAIT_S`] [m/s²] (model choice: 0.05 m/s², the steady-cruise slope limit of issue 12).
const COAST_MAX_ACCELERATION_MPS2: f64 = 0.05;

/// The desired speed counts as steady when it stays within this range \[m/s\] over the whole preview (now and
/// every point ahead): 0.05 m/s² (issue 12's steady slope) over the 5 s the default preview reaches. A target
/// that falls is braked for as before, so the coast only acts at a cruise.
const STEADY_PREVIEW_RANGE_MPS: f64 = 0.25;

/// Whether the desired speed the driver sees now and previews ahead is steady (see
/// [`STEADY_PREVIEW_RANGE_MPS`]).
fn steady_ahead(seen: &Perception) -> bool {
    let (low, high) = seen.desired_speed_ahead_mps.iter().fold(
        (seen.desired_speed_mps, seen.desired_speed_mps),
        |(low, high), &v| (low.min(v), high.max(v)),
    );
    high - low <= STEADY_PREVIEW_RANGE_MPS
}

/// How long the driver takes to feel whether the truck is slowing [s]: long enough that a sample's speed noise
/// does not decide, short against the seconds a coast lasts (model choice).
const FELT_ACCELERATION_TIME_CONSTANT_S: f64 = 0.5;

impl PidDriver {
    /// The PID driver with the settings' gains, filter and lock threshold.
    pub fn new(settings: &DriverSettings) -> Self {
        let (common, pid) = (&settings.common, &settings.pid);
        Self {
            gas: Pid::new(
                pid.gas_kp,
                pid.gas_ki,
                pid.gas_kd,
                common.integration_band_mps,
            )
            .with_derivative_filter(pid.derivative_filter_time_constant_s),
            brake: Pid::new(
                pid.brake_kp,
                pid.brake_ki,
                pid.brake_kd,
                common.integration_band_mps,
            )
            .with_derivative_filter(pid.derivative_filter_time_constant_s),
            gas_filter: PedalFilter::new(
                pid.pedal_filter_time_constant_s,
                pid.pedal_filter_max_step_pct,
            ),
            brake_filter: PedalFilter::new(
                pid.pedal_filter_time_constant_s,
                pid.pedal_filter_max_step_pct,
            ),
            lock_threshold_pct: pid.lock_threshold_pct,
            lock: None,
            ratio: pid
                .gas_gain_scheduling
                .then(|| RatioEstimate::new(common.tyre_radius_m, common.start_total_ratio)),
            reference_total_ratio: pid.gas_reference_total_ratio,
            sample_time_s: common.sample_time_s,
            previous_speed_mps: None,
            felt_acceleration_mps2: 0.0,
            coasted_s: 0.0,
        }
    }

    /// Back to the state of `new`.
    pub fn reset(&mut self) {
        self.gas.reset();
        self.brake.reset();
        self.gas_filter.release();
        self.brake_filter.release();
        self.lock = None;
        if let Some(ratio) = &mut self.ratio {
            ratio.reset();
        }
        self.previous_speed_mps = None;
        self.felt_acceleration_mps2 = 0.0;
        self.coasted_s = 0.0;
    }

    /// Takes the dynamic state of `saved` (an FMU state's, of a PID driver built with the same settings): the
    /// integrals, last measurements, filter positions, lock and ratio estimate. The gains and constants stay
    /// this driver's. Refuses values that are not finite or out of range, and then changes nothing.
    pub fn restore(&mut self, saved: &PidDriver) -> Result<(), String> {
        let mut restored = self.clone();
        restored.gas.restore(&saved.gas)?;
        restored.brake.restore(&saved.brake)?;
        restored.gas_filter.restore(&saved.gas_filter)?;
        restored.brake_filter.restore(&saved.brake_filter)?;
        match (&mut restored.ratio, &saved.ratio) {
            (Some(ratio), Some(saved)) => ratio.restore(saved)?,
            (None, None) => {}
            _ => return Err("the state's PID driver schedules its gains otherwise".to_string()),
        }
        if saved.previous_speed_mps.is_some_and(|v| !v.is_finite())
            || !saved.felt_acceleration_mps2.is_finite()
            || !(saved.coasted_s.is_finite() && saved.coasted_s >= 0.0)
        {
            return Err(format!(
                "the state's PID driver last speed {:?} m/s, felt acceleration {} m/s2 or coasting time {} s is \
                 not a finite number (the time: not negative)",
                saved.previous_speed_mps, saved.felt_acceleration_mps2, saved.coasted_s
            ));
        }
        restored.lock = saved.lock;
        restored.previous_speed_mps = saved.previous_speed_mps;
        restored.felt_acceleration_mps2 = saved.felt_acceleration_mps2;
        restored.coasted_s = saved.coasted_s;
        *self = restored;
        Ok(())
    }

    /// The gas PID's integral [%; at the reference ratio when the gains are scheduled].
    pub fn gas_integral_pct(&self) -> f64 {
        self.gas.integral_pct()
    }

    /// The brake PID's integral [%].
    pub fn brake_integral_pct(&self) -> f64 {
        self.brake.integral_pct()
    }

    /// The pedal the lock currently gives to its controller.
    pub fn locked_pedal(&self) -> Option<Pedal> {
        self.lock
    }

    /// One sample: the desired speed aimed at [m/s], what the driver perceives (speed, gear, engine speed), the
    /// gear stimuli's state, and where the foot is (from the human limits, last sample).
    pub fn pedal_request(
        &mut self,
        reference_mps: f64,
        seen: &Perception,
        gear: GearState,
        foot: Foot,
    ) -> PedalRequest {
        let ts = self.sample_time_s;
        // Algorithm 3: integrate only while this controller's pedal is under the foot (and locked to it); for the
        // gas also only with a gear in and a vehicle that answers. The brakes act whatever the gearbox does, so
        // a shift does not stop the brake integrator.
        let gas_in_use = self.lock == Some(Pedal::Accelerator) && foot.is_on(Pedal::Accelerator);
        let brake_in_use = self.lock == Some(Pedal::Brake) && foot.is_on(Pedal::Brake);
        let gas_may_integrate = gas_in_use && !gear.shifting && gear.answers_gas;

        let speed_mps = seen.speed_mps;
        let previous_speed_mps = self.previous_speed_mps.unwrap_or(speed_mps);
        self.previous_speed_mps = Some(speed_mps);
        self.felt_acceleration_mps2 += ts / (FELT_ACCELERATION_TIME_CONSTANT_S + ts)
            * ((speed_mps - previous_speed_mps) / ts - self.felt_acceleration_mps2);
        let gas_scale = match &mut self.ratio {
            Some(ratio) => {
                ratio.observe(speed_mps, seen.gear, seen.engine_speed_rpm);
                self.reference_total_ratio / ratio.total_ratio()
            }
            None => 1.0,
        };
        let gas_pct = self
            .gas
            .update(reference_mps, speed_mps, ts, gas_may_integrate, gas_scale)
            .pedal_pct;
        // The brake acts when the vehicle is too fast: the same PID on the negated speeds. The brake's force
        // does not depend on the gear, so it is not scheduled.
        let brake_pct = self
            .brake
            .update(-reference_mps, -speed_mps, ts, brake_in_use, 1.0)
            .pedal_pct;

        // Asked to stand still, the driver keeps off the gas and forgets the cruise pedal its integral holds;
        // otherwise that memory would press the gas at a standstill where the error is 0.
        let stopping = reference_mps <= 0.0;
        if stopping {
            self.gas.clear_integral();
        }
        let filtered_gas_pct = if gear.answers_gas && !stopping {
            self.gas_filter.update(gas_pct, ts)
        } else {
            // Gear stimuli, or a stop: the driver lets go of the gas; a retry starts again from 0.
            self.gas_filter.release();
            0.0
        };
        let filtered_brake_pct = self.brake_filter.update(brake_pct, ts);

        // Coast before braking: a little too fast, the driver lifts off the gas and lets the road load take the
        // speed off; the brake only if that does not do it.
        let overspeed_mps = speed_mps - reference_mps;
        self.coasted_s = if overspeed_mps > 0.0 && filtered_gas_pct <= self.lock_threshold_pct {
            self.coasted_s + ts
        } else {
            0.0
        };
        let coasting = overspeed_mps < COAST_OVERSPEED_MPS
            && !stopping
            && steady_ahead(seen)
            && (self.coasted_s < COAST_WAIT_S
                || self.felt_acceleration_mps2 <= COAST_MAX_ACCELERATION_MPS2);
        let lock = self.next_lock(filtered_gas_pct, filtered_brake_pct, !coasting);
        if self.lock == Some(Pedal::Brake) && lock != self.lock {
            // The brake is for the deceleration at hand: a brake integral kept from the last stop would make the
            // next small overspeed brake at once (and hunt between the pedals). The gas integral is kept: it holds
            // the road load, which comes back with the gas.
            self.brake.clear_integral();
        }
        self.lock = lock;
        match self.lock {
            Some(Pedal::Accelerator) => PedalRequest {
                accelerator_pct: filtered_gas_pct,
                brake_pct: 0.0,
            },
            Some(Pedal::Brake) => PedalRequest {
                accelerator_pct: 0.0,
                brake_pct: filtered_brake_pct,
            },
            None => PedalRequest::default(),
        }
    }

    /// The lock (thesis 4.2): a pedal is used above the threshold; the lock passes to the other controller only
    /// when its own pedal is no longer used and the other one wants to be. The brake takes it only when
    /// `may_brake` (not while the driver coasts); once it holds it, it keeps it as before.
    fn next_lock(&self, gas_pct: f64, brake_pct: f64, may_brake: bool) -> Option<Pedal> {
        let used = |pct: f64| pct > self.lock_threshold_pct;
        match self.lock {
            None if gas_pct > 0.0 || (may_brake && brake_pct > 0.0) => {
                Some(if may_brake && brake_pct >= gas_pct {
                    Pedal::Brake
                } else {
                    Pedal::Accelerator
                })
            }
            None => None,
            Some(Pedal::Accelerator) if !used(gas_pct) && may_brake && used(brake_pct) => {
                Some(Pedal::Brake)
            }
            Some(Pedal::Brake) if !used(brake_pct) && used(gas_pct) => Some(Pedal::Accelerator),
            Some(pedal) => Some(pedal),
        }
    }
}

impl Controller for PidDriver {
    const NAME: &'static str = "pid";
    const DESCRIPTION: &'static str =
        "PID driver: gas and brake PIDs, pedal filter, pedal lock, gear stimuli";
    type Settings = PidSettings;
    type State = PidDriver;

    fn new(settings: &DriverSettings, _context: &BuildContext<'_>) -> Result<Self, SettingsError> {
        Ok(PidDriver::new(settings))
    }

    fn request(&mut self, sample: &Sample<'_>) -> PedalRequest {
        self.pedal_request(
            sample.reference_mps,
            sample.seen,
            sample.gear,
            sample.stage.foot(),
        )
    }

    fn reset(&mut self) {
        PidDriver::reset(self);
    }

    /// The whole PID driver; [`PidDriver::restore`] takes only its dynamic part.
    fn snapshot(&self) -> PidDriver {
        self.clone()
    }

    fn restore(&mut self, state: &PidDriver) -> Result<(), String> {
        PidDriver::restore(self, state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restored_pid_driver_keeps_its_own_gains_and_refuses_values_out_of_range() {
        let mut pid = PidDriver::new(&DriverSettings::default());
        let mut saved = PidDriver::new(&DriverSettings {
            pid: PidSettings {
                gas_kp: 0.0,
                lock_threshold_pct: 40.0,
                ..PidSettings::DEFAULT
            },
            ..DriverSettings::default()
        });
        saved.lock = Some(Pedal::Brake);
        pid.restore(&saved).unwrap();
        assert_eq!(pid.lock, Some(Pedal::Brake));
        assert_eq!(
            pid.lock_threshold_pct, 7.0,
            "the threshold stays this driver's"
        );
        assert_eq!(pid.gas.integral_pct(), 0.0);
        // A ratio estimate of 0 would make the scheduled gas gain infinite.
        saved.ratio = Some(RatioEstimate::new(0.492, 0.0));
        assert!(pid.restore(&saved).is_err());
        let unscheduled = PidDriver::new(&DriverSettings {
            pid: PidSettings {
                gas_gain_scheduling: false,
                ..PidSettings::DEFAULT
            },
            ..DriverSettings::default()
        });
        assert!(pid.restore(&unscheduled).is_err(), "another scheduling");
        assert_eq!(
            pid.lock,
            Some(Pedal::Brake),
            "a refused state changes nothing"
        );
    }

    const IN_GEAR: GearState = GearState {
        shifting: false,
        answers_gas: true,
    };

    /// The driver perceiving `speed_mps` in 12th gear (the gains' reference ratio: no scheduling effect).
    fn seen(speed_mps: f64) -> Perception {
        let rpm = speed_mps * 2.64 / 0.492 * 60.0 / (2.0 * std::f64::consts::PI);
        Perception {
            speed_mps,
            gear: 12,
            engine_speed_rpm: rpm,
            ..Perception::default()
        }
    }

    /// Gains small enough that a 0.5 m/s error leaves the gas inside its range (no saturation to freeze it).
    fn settings() -> DriverSettings {
        DriverSettings {
            pid: PidSettings {
                gas_kp: 20.0,
                gas_ki: 5.0,
                gas_kd: 0.0,
                ..PidSettings::DEFAULT
            },
            ..Default::default()
        }
    }

    fn test_driver() -> PidDriver {
        PidDriver::new(&settings())
    }

    /// Runs until the lock and the (pretend) foot are on the gas at a steady demand.
    fn on_gas(driver: &mut PidDriver) {
        for _ in 0..200 {
            driver.pedal_request(10.5, &seen(10.0), IN_GEAR, Foot::On(Pedal::Accelerator));
        }
        assert_eq!(driver.locked_pedal(), Some(Pedal::Accelerator));
    }

    #[test]
    fn integrator_is_frozen_while_shifting() {
        let mut driver = test_driver();
        on_gas(&mut driver);
        let before = driver.gas_integral_pct();
        let shifting = GearState {
            shifting: true,
            answers_gas: true,
        };
        for _ in 0..50 {
            driver.pedal_request(10.5, &seen(10.0), shifting, Foot::On(Pedal::Accelerator));
        }
        assert!(before > 0.0);
        assert_eq!(driver.gas_integral_pct(), before);
        driver.pedal_request(10.5, &seen(10.0), IN_GEAR, Foot::On(Pedal::Accelerator));
        assert!(
            driver.gas_integral_pct() > before,
            "integrates again once the gear is in"
        );
    }

    #[test]
    fn integrator_is_frozen_while_the_other_pedal_is_active() {
        let mut driver = test_driver();
        on_gas(&mut driver);
        let gas_before = driver.gas_integral_pct();
        // Much too fast: the lock passes to the brake and the foot is on it. The gas error is negative, so an
        // integrating gas PID would drain its integral.
        for _ in 0..100 {
            driver.pedal_request(5.0, &seen(10.0), IN_GEAR, Foot::On(Pedal::Brake));
        }
        assert_eq!(driver.locked_pedal(), Some(Pedal::Brake));
        assert_eq!(driver.gas_integral_pct(), gas_before);
        // And the brake PID does not wind up while the foot is still on the gas.
        let mut fresh = test_driver();
        for _ in 0..100 {
            fresh.pedal_request(5.0, &seen(10.0), IN_GEAR, Foot::On(Pedal::Accelerator));
        }
        assert_eq!(fresh.brake_integral_pct(), 0.0);
    }

    #[test]
    fn gas_is_released_when_the_vehicle_does_not_answer() {
        let mut driver = test_driver();
        on_gas(&mut driver);
        let stuck = GearState {
            shifting: true,
            answers_gas: false,
        };
        let request = driver.pedal_request(15.0, &seen(10.0), stuck, Foot::On(Pedal::Accelerator));
        assert_eq!(request.accelerator_pct, 0.0);
    }

    #[test]
    fn lock_keeps_a_used_pedal_against_the_other() {
        let mut driver = test_driver();
        on_gas(&mut driver);
        // Slightly too fast: the gas is still used (its integral carries it), so the brake must wait.
        let request = driver.pedal_request(9.9, &seen(10.0), IN_GEAR, Foot::On(Pedal::Accelerator));
        assert_eq!(driver.locked_pedal(), Some(Pedal::Accelerator));
        assert_eq!(request.brake_pct, 0.0);
    }

    /// Feeds `samples` driver samples of a speed starting at `from_mps` and changing by `slope_mps2`, against a
    /// steady desired 10 m/s (the default gains), and returns the largest brake request.
    fn largest_brake_pct(from_mps: f64, slope_mps2: f64, samples: usize) -> f64 {
        let mut driver = PidDriver::new(&DriverSettings::default());
        let ts = DriverSettings::default().common.sample_time_s;
        (0..samples)
            .map(|k| {
                let speed_mps = from_mps + slope_mps2 * k as f64 * ts;
                let mut perceived = seen(speed_mps);
                perceived.desired_speed_mps = 10.0;
                perceived.desired_speed_ahead_mps = [10.0; crate::PREVIEW_POINTS];
                driver
                    .pedal_request(10.0, &perceived, IN_GEAR, Foot::On(Pedal::Accelerator))
                    .brake_pct
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_little_too_fast_at_a_steady_cruise_the_driver_coasts_while_the_truck_slows() {
        // 0.45 m/s over the target: the brake PID alone asks for 9 %, above the lock threshold.
        assert_eq!(largest_brake_pct(10.45, -0.1, 150), 0.0);
    }

    #[test]
    fn a_truck_that_keeps_gaining_speed_off_the_gas_gets_the_brake_inside_the_coast_band() {
        assert!(largest_brake_pct(10.40, 0.1, 75) > 0.0);
    }

    #[test]
    fn far_too_fast_the_driver_brakes_at_once() {
        assert!(largest_brake_pct(11.0, -0.1, 10) > 0.0);
    }
}
